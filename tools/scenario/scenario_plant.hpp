#pragma once
// crane-scenario's plant: the fixed-rope sim::NonlinearCrane, or with the scenario's plant.hoist
// the sim::CraneWithHoist whose hoist drive follows a rope speed reference (the daemon's hoist
// reference from the operator's up/down presses, control::HoistReference). One interface, so
// that the runner's loop is the same for both.

#include <optional>

#include "control/hoist_reference.hpp"
#include "tools/scenario/scenario_config.hpp"
#include "tools/sim/crane_with_hoist.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::scenario {

class ScenarioPlant {
 public:
  // At rest; with a hoist the drive is enabled (the brake open) and holds the load at
  // plant.hoist.initial_rope_length_m. Throws std::invalid_argument for bad parameters.
  // period_s: the controller's PID period (the hoist reference's period).
  ScenarioPlant(const ScenarioConfig& scenario, double period_s);

  bool hoisting() const { return hoist_.has_value(); }
  sim::PlantState state() const;  // cart and pendulum
  double rope_length_m() const;   // the hoist's measured rope (fixed: the plant's)
  double rope_speed_mps() const;  // > 0 pays out (lowers)
  double hoist_reference_mps() const { return hoist_reference_mps_; }
  double payload_velocity_mps() const;  // horizontal

  // One PID period at time t_s of the scenario: the hoist reference from its presses at the
  // measured rope, then the plant with the forces held.
  void step(double t_s, double force_n, double disturbance_n, double dt_s);

 private:
  const ScenarioConfig& scenario_;
  std::optional<sim::NonlinearCrane> fixed_;
  std::optional<sim::CraneWithHoist> hoist_;
  std::optional<control::HoistReference> reference_;
  double hoist_reference_mps_ = 0.0;
};

// The hoist reference crane-scenario drives the hoist with: the daemon's, its soft limits at the
// hoist's end stops (min/max_rope_length_m), its speed and acceleration the drive's limits.
control::HoistReferenceConfig scenario_hoist_reference(const sim::HoistPlantSettings& h,
                                                       double period_s);

}  // namespace antisway::scenario
