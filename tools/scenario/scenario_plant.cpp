#include "tools/scenario/scenario_plant.hpp"

namespace antisway::scenario {

control::HoistReferenceConfig scenario_hoist_reference(const sim::HoistPlantSettings& h,
                                                       double period_s) {
  return control::HoistReferenceConfig{.rope_length_min_m = h.min_rope_length_m,
                                       .rope_length_max_m = h.max_rope_length_m,
                                       .speed_max_mps = h.drive.max_speed_mps,
                                       .acceleration_max_mps2 = h.drive.max_accel_mps2,
                                       .period_s = period_s};
}

ScenarioPlant::ScenarioPlant(const ScenarioConfig& scenario, double period_s)
    : scenario_(scenario) {
  if (!scenario.hoist) {
    fixed_.emplace(scenario.plant);
    fixed_->reset(sim::PlantState{});
    return;
  }
  const sim::HoistPlantSettings& h = *scenario.hoist;
  hoist_.emplace(sim::hoisting_plant_params(scenario.plant, h), h.drive, h.loop_period_s);
  hoist_->reset(sim::hoisting_state(sim::PlantState{}, h));
  hoist_->set_hoist_enabled(true, 0.0);
  reference_.emplace(scenario_hoist_reference(h, period_s));
}

sim::PlantState ScenarioPlant::state() const {
  if (fixed_) return fixed_->state();
  const sim::HoistingState& s = hoist_->plant().state();
  return sim::PlantState{s.cart_pos_m, s.cart_vel_mps, s.theta_rad, s.theta_dot_rad_s, s.stuck};
}

double ScenarioPlant::rope_length_m() const {
  return fixed_ ? scenario_.plant.crane.rope_length_m : hoist_->plant().state().rope_length_m;
}

double ScenarioPlant::rope_speed_mps() const {
  return fixed_ ? 0.0 : hoist_->plant().state().rope_speed_mps;
}

double ScenarioPlant::payload_velocity_mps() const {
  return fixed_ ? fixed_->payload_velocity_mps() : hoist_->plant().payload_velocity_mps();
}

void ScenarioPlant::step(double t_s, double force_n, double disturbance_n, double dt_s) {
  if (fixed_) {
    fixed_->step(force_n, disturbance_n, dt_s);
    return;
  }
  const bool up = scenario_.hoist_up_pressed(t_s), down = scenario_.hoist_down_pressed(t_s);
  const control::HoistCommand command = up == down ? control::HoistCommand::kNone
                                        : up       ? control::HoistCommand::kUp
                                                   : control::HoistCommand::kDown;
  hoist_reference_mps_ = reference_->step(command, rope_length_m());
  hoist_->step(force_n, disturbance_n, hoist_reference_mps_, dt_s);
}

}  // namespace antisway::scenario
