#pragma once
// The YAML sections crane-scenario's scenario files and crane-sim's world files have in common,
// read by one reader with one set of limits so that a value one tool takes the other does not
// refuse: the plant, a sensor channel's noise and delay, and the timeline (buttons,
// disturbances). Read strictly (config::Section): a value of the wrong type or range is logged
// naming file:line:column and the dotted key.
//
//   plant:    cart_mass_kg, payload_mass_kg, rope_length_m, cart_viscous_friction_ns_per_m,
//             rope_damping_nms_per_rad, gravity_mps2, coulomb_static_n, coulomb_sliding_n,
//             stick_velocity_mps, max_substep_s (crane-scenario: and `hoist`, hoist_plant.hpp)
//   channel:  noise_std, delay_samples
//   timeline: duration_s (default 15), buttons: [{direction: forward|backward, press_s,
//             release_s}], disturbances: [{start_s, end_s (default: forever), force_n}]

#include <optional>

#include "common/config/yaml_section.hpp"
#include "tools/sim/hoist_plant.hpp"
#include "tools/sim/nonlinear_crane.hpp"
#include "tools/sim/sensors.hpp"
#include "tools/sim/timeline.hpp"

namespace antisway::sim {

// A sensor delay of 10 s at 1 kHz: far beyond any sensor, still a small ring buffer.
inline constexpr int kMaxDelaySamples = 10000;
// RK4 sub-steps: below 1 us the run takes hours, above 1 ms the stick-slip friction is coarse.
inline constexpr double kMinSubstepS = 1e-7;
inline constexpr double kMaxSubstepS = 1e-3;

// Reads the whole `plant` section (and finishes it). With `hoist`, its optional `hoist`
// subsection (hoist_plant.hpp; initial_rope_length_m defaults to the plant's rope_length_m) is
// read into it; without, such a subsection is an unknown key.
void read_plant(config::Section s, PlantParams& p,
                std::optional<HoistPlantSettings>* hoist = nullptr);
// Reads noise_std and delay_samples; the caller reads its own keys of the channel and finishes.
void read_channel_noise_and_delay(config::Section& s, SensorChannelParams& c);
// Reads `buttons` and `disturbances` of `s`, each list present replacing the default one; the
// caller reads the section's other keys and finishes.
void read_timeline(config::Section& s, Timeline& t);

}  // namespace antisway::sim
