#pragma once
// The daemon's CAN side from YAML: the bus (interface, bit rate, SYNC period, the master's own
// node id and heartbeat), and per device its node id, expected identity (0x1018), heartbeat
// times, PDO COB-IDs and device settings: the CiA 402 drive (mode, scaling), the CiA 410
// inclinometer (resolution, mounting), and the operator's buttons (CiA 401 over CAN or GPIO).
//
// Sections read: can, drive, inclinometer, buttons, hoist (optional). Every key is optional (absent
// keys keep CanConfig's defaults, which are the README's CANopen defaults ("CANopen on the bus")
// and crane-sim's scaling); the values are checked against each other. Integers that CANopen writes
// in hex (identity, COB-IDs) may be given as 0x... or in decimal.
//
// Times in the object dictionary are whole milliseconds (0x1016, 0x1017): those keys say _ms and
// are kept in ms; everything else is SI.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/config/yaml_section.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "drivers/devices/commissioning.hpp"
#include "drivers/devices/drive_scaling.hpp"
#include "drivers/devices/hoist_drum.hpp"
#include "drivers/devices/operator_inputs.hpp"

namespace antisway::config {

// The CANopen communication settings of one slave node.
struct CanNodeConfig {
  drivers::canopen::NodeId node_id = 0;
  std::optional<drivers::IdentityCheck> identity;  // nullopt: 0x1018 is not checked
  std::uint16_t heartbeat_producer_ms = 100;       // written to the node's 0x1017 (0 = none)
  // The master's consumer time for this node's heartbeat (0 = not watched); > the producer time.
  std::uint16_t heartbeat_timeout_ms = 250;
  // The node's own consumer time for the master's heartbeat, written to its 0x1016:01 as
  // (master node id << 16) | ms, so it stops by itself if the master dies (0 = not written).
  std::uint16_t master_heartbeat_timeout_ms = 0;
};

inline CanNodeConfig can_node(drivers::canopen::NodeId id, std::uint16_t master_timeout_ms = 0) {
  CanNodeConfig n;
  n.node_id = id;
  n.master_heartbeat_timeout_ms = master_timeout_ms;
  return n;
}

struct DriveCanConfig {
  CanNodeConfig node = can_node(1, 250);
  drivers::cia402::Mode mode = drivers::cia402::Mode::kCyclicSynchronousTorque;
  // counts_per_metre == 0: derived from counts_per_motor_revolution, gear_ratio, wheel_radius_m.
  drivers::DriveScalingConfig scaling{
      .counts_per_motor_revolution = 4096.0, .gear_ratio = 10.0, .wheel_radius_m = 0.05};
  // true: rated torque read from 0x6076 at commissioning (scaling.rated_torque_mnm unused).
  bool rated_torque_from_device = true;
  bool clear_halt_before_mode_change = true;
  // true: commissioning writes can.sync_period_s to the drive's 0x1006 (communication cycle
  // period, us), which a cyclic synchronous mode needs to know the cycle it is commanded in.
  bool write_cycle_period = true;
  std::uint32_t tpdo1_cob_id = 0x181;  // statusword + velocity actual
  std::uint32_t tpdo2_cob_id = 0x281;  // position actual + torque actual
  std::uint32_t rpdo1_cob_id = 0x201;  // controlword + target torque / velocity (+ offset)
  // RPDO1's event timer (0x1400:05, ms), which CiA 301 makes a deadline for an RPDO: no RPDO1
  // for this long and the drive reacts as for a lost connection (CiA 402 0x6007, typically a
  // quick stop). 0 = not written. Given in the file: a drive without the object fails
  // commissioning; the default is only tried (a warning if the drive lacks it).
  std::uint16_t rpdo1_deadline_ms = 0;
  bool rpdo1_deadline_given = false;
  // The drive's own limits, written at commissioning and read back (nullopt: not written). A
  // limit given in the file fails commissioning on a drive without the object; a derived one
  // (derive_drive_speed_limits) is only tried, with a warning.
  std::optional<double> max_profile_velocity_mps;    // 0x607F, in the drive's velocity units
  std::optional<double> max_motor_speed_mps;         // 0x6080, as motor rpm
  std::optional<std::uint16_t> max_torque_permille;  // 0x6072, per mille of 0x6076
  bool max_profile_velocity_given = false;
  bool max_motor_speed_given = false;
};

// The share by which the drive's derived speed limits exceed the controller's cart speed limit:
// high enough that the drive never clips the controller's own commands (the velocity loop
// overshoots its reference by a few per cent), low enough to catch a runaway early.
inline constexpr double kDriveSpeedLimitMargin = 1.2;

// The speed limits the file does not give, from the controller's largest cart speed
// (limits.cart_velocity_max_mps / _min_mps): kDriveSpeedLimitMargin times it for 0x607F and 0x6080.
void derive_drive_speed_limits(DriveCanConfig& drive, double cart_speed_max_mps);

struct InclinometerCanConfig {
  CanNodeConfig node = can_node(2);
  std::uint32_t tpdo1_cob_id = 0x182;  // slope 0x6010
  // 0x6000 in 0.001 deg; nullopt: read from the device at commissioning.
  std::optional<std::uint16_t> resolution_mdeg;
  double mounting_offset_rad = 0.0;  // angle = sign * slope - offset
  bool invert_sign = false;
  double stale_after_s = 0.02;
  double max_abs_angle_rad = 0.5;
};

// The hoist drive (issue 15): a CiA 402 drive in velocity mode (its own speed loop and brake),
// whose position actual gives the rope length through the drum (HoistDrumConfig). The section is
// optional: without it the rope length is the configured one, fixed, as before.
struct HoistCanConfig {
  CanNodeConfig node = can_node(4, 250);
  // Cyclic synchronous velocity (mode 9): the drive's own speed loop follows the target
  // velocity of each SYNC (profile velocity is not supported yet).
  drivers::HoistDrumConfig drum{.increments_per_motor_revolution = 4096.0,
                                .gear_ratio = 20.0,
                                .drum_diameter_m = 0.2,
                                .reeving = 1,
                                .rated_torque_mnm = 2000.0,
                                .rope_length_at_reference_m = 1.5};
  std::uint32_t tpdo1_cob_id = 0x184;  // statusword + velocity actual
  std::uint32_t tpdo2_cob_id = 0x284;  // position actual (rope length) + torque actual
  std::uint32_t rpdo1_cob_id = 0x204;  // controlword + target velocity
  // Soft limits: the hoist's reference is ramped to stop at them (the hook's end positions).
  double rope_length_min_m = 0.5;
  double rope_length_max_m = 10.0;
  double speed_max_mps = 0.5;
  double acceleration_max_mps2 = 0.5;
  // The CiA 401 module's input bits for the hoist buttons (buttons.source can).
  unsigned up_bit = 2;
  unsigned down_bit = 3;
};

enum class ButtonSource : std::uint8_t { kCan, kGpio };

struct ButtonsConfig {
  ButtonSource source = ButtonSource::kCan;
  // source can: the CiA 401 I/O module (not on the bus with source gpio).
  CanNodeConfig node = can_node(3);
  std::uint32_t tpdo1_cob_id = 0x183;  // digital inputs 0x6000:01 (one byte)
  unsigned forward_bit = 0;            // 0..7 of that byte
  unsigned backward_bit = 1;
  bool active_low = false;
  unsigned debounce_samples = 3;  // one sample per PDO, i.e. per SYNC
  double stale_after_s = 0.1;     // no PDO for this long: buttons read released (0 = never)
  // source gpio: one sample per control cycle.
  drivers::GpioInputsConfig gpio;
};

struct CanConfig {
  std::string interface = "vcan0";
  double bitrate_bps = 1'000'000.0;  // for the bus-load estimate (the interface's own setting)
  double sync_period_s = 0.001;      // SYNC 0x080, one control cycle
  drivers::canopen::NodeId master_node_id = 127;  // the daemon's heartbeat is 0x700 + this
  std::uint16_t master_heartbeat_ms = 100;        // 0 = the master sends no heartbeat
  double sdo_timeout_s = 0.2;                     // SDO response timeout at commissioning
  DriveCanConfig drive;
  InclinometerCanConfig inclinometer;
  ButtonsConfig buttons;
  std::optional<HoistCanConfig> hoist;  // the `hoist` section, when the file has one
};

// Reads the sections can, drive, inclinometer, buttons and hoist (when present) of `root` into
// `out` (absent keys keep out's values) and checks them against each other. Issues go to root's
// log, each with file, line, column and key. Other top-level sections are left alone: root.finish()
// is the caller's.
void read_can_config(Section& root, CanConfig& out);

// What a configuration that is valid still leaves unsafe, for --check-config: torque mode
// without an RPDO deadline or without the drive watching the master's heartbeat.
std::vector<std::string> can_config_warnings(const CanConfig& config);

// The CiA 301 restricted CAN-IDs (Table 2 of 7.3.5), which no PDO may use.
bool is_restricted_can_id(std::uint32_t id);

}  // namespace antisway::config
