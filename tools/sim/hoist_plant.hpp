#pragma once
// The simulated hoist's physical settings, as crane-sim's `hoist` section and crane-scenario's
// `plant.hoist` section both give them, read by one reader with one set of limits: the rope's
// initial length and end stops, the drive's speed loop and limits, the drum. crane-sim adds the
// bus side (node id, drum scaling in encoder increments, rated torque: hoist_402.hpp).
//
//   initial_rope_length_m, min_rope_length_m, max_rope_length_m, speed_bandwidth_rad_s,
//   integral_corner_rad_s, tuned_mass_kg, max_speed_mps, max_accel_mps2, max_force_n,
//   loop_period_s, drum_mass_kg, hoist_friction_ns_per_m

#include "common/config/yaml_section.hpp"
#include "tools/sim/crane_with_hoist.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::sim {

struct HoistPlantSettings {
  double initial_rope_length_m = 1.5;
  // The drive's end stops (crane-sim: EMCY 0x8612 there; the plant's own ends lie
  // end_stop_margin_m() beyond them).
  double min_rope_length_m = 0.5;
  double max_rope_length_m = 5.0;
  HoistDriveParams drive;
  double loop_period_s = 0.001;          // the hoist drive's speed loop
  double drum_mass_kg = 0.0;             // the plant's drum inertia referred to the rope
  double hoist_friction_ns_per_m = 0.0;  // the drum's viscous friction referred to the rope
};

// Reads the keys above into `h` and checks them together (initial length within the end stops,
// the end stops ordered and beyond the margin); the caller reads its own keys and finishes.
void read_hoist_plant(config::Section& s, HoistPlantSettings& h);

// A loop period at full speed, twice, and a centimetre for the speed loop's overshoot: how far
// past an end stop the plant lets the rope go before it counts as a crash.
double end_stop_margin_m(const HoistPlantSettings& h);

// The hoisting plant of `plant` (its crane and cart friction) with this hoist, its rope at the
// initial length and its ends end_stop_margin_m() beyond the end stops.
HoistingPlantParams hoisting_plant_params(const PlantParams& plant, const HoistPlantSettings& h);

// `x` with the rope at rest at the initial length.
HoistingState hoisting_state(const PlantState& x, const HoistPlantSettings& h);

}  // namespace antisway::sim
