#pragma once
// The world crane-sim plays, from a YAML file: the plant, its initial state, the sensor chain,
// the period, the node ids and device settings, the operator's button timeline, disturbance
// forces, and faults to inject. Read strictly (config::Section): an unknown key or a value of
// the wrong type or range is an error naming file:line:column:key, all of them at once.
//
// File layout (every key optional; absent keys keep paper_sim_scenario()'s values; plant, the
// sensor channels and scenario are read as crane-scenario reads them, tools/sim/world_reader.hpp,
// with the same limits, e.g. delay_samples <= 10000, max_substep_s in [1e-7, 1e-3]):
//   plant:         cart_mass_kg, payload_mass_kg, rope_length_m, cart_viscous_friction_ns_per_m,
//                  rope_damping_nms_per_rad, gravity_mps2, coulomb_static_n, coulomb_sliding_n,
//                  stick_velocity_mps, max_substep_s
//   initial_state: cart_pos_m, cart_vel_mps, theta_rad, theta_dot_rad_s
//   sensors:       seed, and cart_position / cart_velocity / theta: {noise_std, delay_samples}
//                  (quantisation is the devices' own: encoder increments, 0x6000 resolution)
//   timing:        period_s (physics per SYNC in lockstep, timer period on the wall clock)
//   nodes:         drive, inclinometer, io (node ids 1..127, distinct)
//   communication: heartbeat_producer_ms, master_node, master_heartbeat_timeout_ms,
//                  tpdo_transmission_type, tpdo_event_timer_ms
//   drive:         encoder_increments_per_rev, gear_motor_revs, gear_shaft_revs, wheel_radius_m,
//                  loop_period_s (the drive's own loop: sub-steps of each SYNC period),
//                  rated_torque_mnm, max_torque_permille, velocity_kp_n_per_mps, velocity_ti_s,
//                  profile_deceleration_mps2, quick_stop_deceleration_mps2, velocity_window_mps,
//                  initial_mode (0, 9, 10), extra_default_pdos (RPDO2..4 with the controlword
//                  and TPDO3..4 valid by default, as some drives ship: drive_402.hpp)
//   inclinometer:  resolution_mdeg (1, 10, 100, 1000)
//   io:            forward_bit, backward_bit, hoist_up_bit (2), hoist_down_bit (3),
//                  external_buttons_cob_id (0 = off)
//   scenario:      duration_s (antiswayd-sim's run without --duration; default 15),
//                  buttons: [{direction: forward|backward, press_s, release_s}] and the
//                  hoist's [{axis: hoist, direction: up|down, press_s, release_s}],
//                  disturbances: [{start_s, end_s, force_n}]
//   hoist:         (optional: present, crane-sim runs sim::CraneWithHoist with the hoist drive
//                  as node 4, hoist_402.hpp; absent, sim::NonlinearCrane as before)
//                  node_id (default 4), initial_rope_length_m, min_rope_length_m,
//                  max_rope_length_m, encoder_increments_per_rev, gear_motor_revs, gear_drum_revs,
//                  drum_diameter_m, reeving, rope_length_at_reference_m (default: the initial
//                  length), reference_position_increments, rated_torque_mnm,
//                  speed_bandwidth_rad_s, integral_corner_rad_s, tuned_mass_kg, max_speed_mps,
//                  max_accel_mps2, max_force_n, loop_period_s, velocity_window_mps, drum_mass_kg,
//                  hoist_friction_ns_per_m. The plant's rope length is initial_rope_length_m
//                  (plant.rope_length_m does not apply).
//   faults:        [{at_s, until_s, node: drive|inclinometer|io|hoist,
//                    kind: silent|emcy|frozen|disconnected|out_of_range, code, error_register,
//                    slope_deg, rope_length_m}]
//                  silent: the node sends nothing but still receives (a dead transmitter);
//                  disconnected: it neither sends nor receives (a cut cable: its own timers run
//                    on, so a drive's master-heartbeat consumer 0x1016 times out and the drive
//                    stops by itself); emcy: one EMCY (the drive also enters Fault);
//                  frozen (inclinometer only): the last slope is reported on;
//                  out_of_range on the inclinometer: the slope reads slope_deg (default 90 deg,
//                    beyond the measuring range of a rope-angle sensor and far beyond the
//                    master's plausible sway angle), as a sensor past its range end reports;
//                  out_of_range on the hoist: its position actual value reports rope_length_m
//                    (required) whatever the rope does, as a slipped or broken encoder would;
//                  code/error_register: emcy only; slope_deg, rope_length_m: out_of_range only;
//                  until_s: all but emcy, default forever.
// Times are simulated seconds from the first physics step.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tools/crane_sim/drive_402.hpp"
#include "tools/crane_sim/hoist_402.hpp"
#include "tools/crane_sim/inclinometer_410.hpp"
#include "tools/crane_sim/io_module_401.hpp"
#include "tools/crane_sim/slave_side.hpp"
#include "tools/sim/nonlinear_crane.hpp"
#include "tools/sim/sensors.hpp"
#include "tools/sim/timeline.hpp"

namespace antisway::crane_sim {

enum class FaultKind { kSilent, kEmcy, kFrozenSensor, kDisconnected, kOutOfRange };
enum class SimDevice { kDrive, kInclinometer, kIo, kHoist };

const char* to_string(FaultKind kind);
const char* to_string(SimDevice device);

struct FaultInjection {
  double at_s = 0.0;
  double until_s = std::numeric_limits<double>::infinity();
  SimDevice device = SimDevice::kDrive;
  FaultKind kind = FaultKind::kSilent;
  std::uint16_t emcy_code = 0x1000;  // generic error
  std::uint8_t error_register = 0;   // bits besides the generic one
  double slope_deg = 90.0;           // out_of_range: the slope reported
  double rope_length_m = 0.0;        // out_of_range on the hoist: the rope its position reports
};

// The plant and the timeline are crane-scenario's (tools/sim/world_reader.hpp, timeline.hpp).
struct SimScenario : sim::Timeline {
  sim::PlantParams plant;
  sim::PlantState initial_state;
  sim::SensorParams sensors;
  double period_s = 0.001;
  NodeCommSettings comm;
  DriveSettings drive;
  InclinometerSettings inclinometer;
  IoModuleSettings io;
  std::optional<HoistSettings> hoist;  // absent: the fixed-rope plant
  std::vector<FaultInjection> faults;
};

// The paper's section V plant: cart 49.4 kg, payload 10 kg, rope 1.5 m, 10 Ns/m, Coulomb 150 N,
// forward button 1-6 s, +500 N on the cart from 9 s.
SimScenario paper_sim_scenario();

// Throws config::ConfigError listing every issue.
SimScenario load_sim_scenario(const std::string& path);

}  // namespace antisway::crane_sim
