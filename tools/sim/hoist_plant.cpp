#include "tools/sim/hoist_plant.hpp"

namespace antisway::sim {

using config::Range;

void read_hoist_plant(config::Section& s, HoistPlantSettings& h) {
  const Range length = Range::positive();
  s.number("initial_rope_length_m", h.initial_rope_length_m, length);
  s.number("min_rope_length_m", h.min_rope_length_m, length);
  s.number("max_rope_length_m", h.max_rope_length_m, length);
  HoistDriveParams& d = h.drive;
  s.number("speed_bandwidth_rad_s", d.speed_bandwidth_rad_s, Range::positive());
  s.number("integral_corner_rad_s", d.integral_corner_rad_s, Range::non_negative());
  s.number("tuned_mass_kg", d.tuned_mass_kg, Range::positive());
  s.number("max_speed_mps", d.max_speed_mps, Range::positive());
  s.number("max_accel_mps2", d.max_accel_mps2, Range::positive());
  s.number("max_force_n", d.max_force_n, Range::positive());
  s.number("loop_period_s", h.loop_period_s, Range{0.0, 0.01, true, false});
  s.number("drum_mass_kg", h.drum_mass_kg, Range::non_negative());
  s.number("hoist_friction_ns_per_m", h.hoist_friction_ns_per_m, Range::non_negative());
  if (h.max_rope_length_m <= h.min_rope_length_m) {
    s.error("max_rope_length_m", "must be greater than min_rope_length_m");
  }
  if (h.initial_rope_length_m < h.min_rope_length_m ||
      h.initial_rope_length_m > h.max_rope_length_m) {
    s.error("initial_rope_length_m", "must be within [min_rope_length_m, max_rope_length_m]");
  }
  if (h.min_rope_length_m <= end_stop_margin_m(h)) {
    s.error("min_rope_length_m",
            "must exceed the end stop margin 0.01 m + 2 * max_speed_mps * loop_period_s");
  }
}

double end_stop_margin_m(const HoistPlantSettings& h) {
  return 0.01 + 2.0 * h.drive.max_speed_mps * h.loop_period_s;
}

HoistingPlantParams hoisting_plant_params(const PlantParams& plant, const HoistPlantSettings& h) {
  HoistingPlantParams p;
  p.crane = plant.crane;
  p.crane.rope_length_m = h.initial_rope_length_m;
  p.drum_mass_kg = h.drum_mass_kg;
  p.hoist_friction_ns_per_m = h.hoist_friction_ns_per_m;
  p.min_rope_length_m = h.min_rope_length_m - end_stop_margin_m(h);
  p.max_rope_length_m = h.max_rope_length_m + end_stop_margin_m(h);
  p.coulomb_static_n = plant.coulomb_static_n;
  p.coulomb_sliding_n = plant.coulomb_sliding_n;
  p.stick_velocity_mps = plant.stick_velocity_mps;
  p.max_substep_s = plant.max_substep_s;
  return p;
}

HoistingState hoisting_state(const PlantState& x, const HoistPlantSettings& h) {
  HoistingState s;
  s.cart_pos_m = x.cart_pos_m;
  s.cart_vel_mps = x.cart_vel_mps;
  s.theta_rad = x.theta_rad;
  s.theta_dot_rad_s = x.theta_dot_rad_s;
  s.rope_length_m = h.initial_rope_length_m;
  s.stuck = x.stuck;
  return s;
}

}  // namespace antisway::sim
