#pragma once
// The simulated CiA 402 servo drive (node 1 by default) that moves the cart.
//
// Objects (besides the CiA 301 ones of SlaveNode):
//   0x6007 abort connection option i16 rw {0 none, 1 fault, 2 disable voltage, 3 quick stop},
//          default 3: the reaction to an RPDO deadline miss (0x1400 sub 5, the master's RPDO1
//          stopped coming); the lost master heartbeat (0x1016) always faults (see below)
//   0x603F error code u16 ro            0x6040 controlword u16 rw (RPDO)
//   0x6041 statusword u16 ro (TPDO)     0x605A quick stop option i16 rw {0,1,2,5,6}, default 2
//   0x605D halt option i16 rw {1}       0x605E fault reaction option i16 rw {0}
//   0x6060 modes of operation i8 rw {0, 9 CSV, 10 CST} (RPDO)   0x6061 modes display i8 ro
//   0x6064 position actual i32 ro (increments)                 0x606C velocity actual i32 ro
//   0x606D velocity window u16 rw (increments/s)               0x6071 target torque i16 rw
//   0x6072 max torque u16 rw (per mille)   0x6076 motor rated torque u32 rw (mNm, >= 1)
//   0x607F max profile velocity u32 rw (increments/s)   0x6080 max motor speed u32 rw (rpm)
//   0x6077 torque actual i16 ro (per mille of 0x6076)
//   0x6084 profile deceleration u32 rw (increments/s^2, the halt ramp)
//   0x6085 quick stop deceleration u32 rw (increments/s^2)
//   0x608F position encoder resolution: sub 1 increments, sub 2 motor revolutions (ro)
//   0x6091 gear ratio: sub 1 motor revolutions, sub 2 shaft revolutions (ro)
//   0x6092 feed constant: sub 1 feed in um (the wheel circumference), sub 2 shaft revolutions (ro)
//   0x60B2 torque offset i16 rw (per mille)   0x60FF target velocity i32 rw (increments/s)
//   0x6502 supported drive modes u32 ro = 0x300 (CSV bit 8, CST bit 9)
//
// Scaling, so that the master can check it by SDO: position and velocity are in encoder
// increments (per second): increments per metre = 0x608F:1 / 0x608F:2 * 0x6091:1 / 0x6091:2 /
// (0x6092:1 um * 1e-6 / 0x6092:2). Torques are per mille of 0x6076; the force on the cart is
// torque * gear ratio / wheel radius. Defaults: 4096 increments per motor revolution, gear 10:1,
// wheel radius 0.05 m (so 130 380 increments per metre), rated torque 5 Nm, i.e. 1 N on the cart
// per mille, and max torque 1000 per mille (1000 N, the paper's force limit). The motor's
// current loop is ideal (torque actual = command after the limit); motor inertia is part of the
// cart mass.
//
// Default PDOs: RPDO1 0x200+id: controlword + target torque (CST); TPDO1 0x180+id: statusword +
// velocity actual; TPDO2 0x280+id: position actual + torque actual; all synchronous (type 1).
// With extra_default_pdos (like a drive that ships CiA 402's predefined set valid): RPDO2
// 0x300+id controlword + modes of operation, RPDO3 0x400+id controlword + target velocity,
// RPDO4 0x500+id controlword + target torque (all event-driven, type 255: they act at once);
// TPDO3 0x380+id statusword + position actual, TPDO4 0x480+id statusword + velocity actual
// (synchronous, as the other TPDOs). A master that does not invalidate them gets two TPDOs per
// SYNC more and three more COB-IDs that write the controlword.
//
// State machine (CiA 402 / IEC 61800-7-201 fig. "power drive system"): not ready to switch on
// -> switch on disabled at power-on; commands shutdown (xxxx x110), switch on (xxxx 0111),
// enable operation (xxxx 1111, also 3+4 from ready to switch on), disable voltage (xxxx xx0x),
// quick stop (xxxx x01x), disable operation; fault reset on the rising edge of bit 7. A fault
// (fault reaction option 0: disable the drive, the motor coasts) goes straight to Fault with
// EMCY; the fault reaction state is not observable.
// Statusword: bits 0-3, 5, 6 from the state; bit 4 voltage enabled (the simulated DC link is
// always powered); bit 9 remote (always); bit 10 target reached (operation enabled or quick
// stop: CSV |v - target| <= window, CST torque not limited, halted or quick-stopped: |v| <=
// window); bit 11 internal limit active (torque limited); bit 12 "drive follows the command
// value" (operation enabled in mode 9 or 10, not halted).
// E.g. switch on disabled 0x0250, ready to switch on 0x0231, switched on 0x0233, operation
// enabled at rest in CST with target torque 0: 0x1637, fault 0x0218.
//
// Speed limit: the smaller of 0x607F and 0x6080 (as cart speed). In CSV the target velocity is
// clamped to it; in CST the force is bounded by a proportional speed limiter, kp * (limit - v)
// in the direction of motion (kp of the velocity loop), so the cart settles at the limit
// however hard the master pushes. Defaults 10 m/s and 20000 rpm (10.5 m/s): no limit in
// practice until the master writes its own.
//
// Mode 9 (CSV): the drive's own velocity loop, a PI in the ISA form on the measured cart
// velocity, F = kp * (e + 1/ti * integral e) + torque offset, with conditional integration at
// the torque limit (defaults kp 3000 N/(m/s), ti 0.05 s: for the paper's 59.4 kg of cart and
// payload about 31 rad/s, damping 0.8). Halt (bit 8) and quick stop ramp the velocity reference
// to zero with 0x6084 / 0x6085 through the same loop, in either mode; a quick stop with option
// 1 or 2 ends in switch on disabled when stopped, with 5 or 6 it stays in quick stop active,
// with 0 the drive is disabled at once.

#include <cstdint>
#include <deque>
#include <utility>

#include "drivers/devices/cia402_state.hpp"
#include "tools/crane_sim/cia402_objects.hpp"
#include "tools/crane_sim/slave_side.hpp"
#include "tools/sim/sensors.hpp"

namespace antisway::crane_sim {

struct DriveSettings {
  NodeId node = 1;
  std::uint32_t encoder_increments_per_rev = 4096;
  std::uint32_t gear_motor_revs = 10;
  std::uint32_t gear_shaft_revs = 1;
  double wheel_radius_m = 0.05;
  std::uint32_t rated_torque_mnm = 5000;
  std::uint16_t max_torque_permille = 1000;
  double velocity_kp_n_per_mps = 3000.0;
  double velocity_ti_s = 0.05;
  // The drive's own loop (velocity loop, ramps, torque) runs at this period or faster, whatever
  // the SYNC period: a SYNC period of 10 ms is stepped as 10 sub-steps of 1 ms.
  double loop_period_s = 0.001;
  double profile_deceleration_mps2 = 2.0;
  double quick_stop_deceleration_mps2 = 5.0;
  double velocity_window_mps = 0.01;
  std::int8_t initial_mode = 10;
  // A drive that answers late: its state machine (and halt) follows each controlword only this
  // long after it arrived, on the drive's own clock (its loop steps); 0 = at once. With
  // never_answers it ignores the controlword altogether (it stays in Switch on disabled, or in
  // Fault), while its statusword still goes out.
  double answer_delay_s = 0.0;
  bool never_answers = false;
  double max_profile_velocity_mps = 10.0;     // 0x607F default
  std::uint32_t max_motor_speed_rpm = 20000;  // 0x6080 default
  bool extra_default_pdos = false;            // RPDO2..4 and TPDO3..4 valid by default (see above)
};

// The CiA 402 state machine's states, the master's own vocabulary (its to_string too).
using Cia402State = drivers::cia402::State;
using drivers::cia402::to_string;

class Drive402 final : public SlaveNode {
 public:
  // Throws std::invalid_argument for bad scaling (zero wheel radius, increments or revolutions).
  Drive402(CanBus& bus, const DriveSettings& settings, const NodeIdentity& identity,
           const NodeCommSettings& comm);

  // Before the physics step: the force on the cart for this period [N].
  double compute_force_n(const sim::SensorReadings& readings, double dt_s);
  // After the step: position, velocity and torque actual values and the statusword.
  void update_feedback(const sim::SensorReadings& readings);

  // Enters Fault (from any state but Fault) and sends EMCY `code`; 0x603F holds the code.
  void raise_fault(std::uint16_t code, std::uint8_t register_bits);

  Cia402State state() const { return state_; }
  std::uint16_t statusword() const { return static_cast<std::uint16_t>(statusword_->value); }
  double increments_per_metre() const { return increments_per_m_; }
  double newton_per_permille() const;
  double last_force_n() const { return force_n_; }

 protected:
  void on_rpdo_committed() override;
  void on_heartbeat_lost(std::uint64_t now_ns) override;
  void on_rpdo_timeout(unsigned rpdo_number, std::uint64_t now_ns) override;
  void on_reset_application() override;
  void on_object_written(const OdEntry& entry) override;

 private:
  void evaluate_controlword();
  // The controlword as it arrived (RPDO or SDO), and the one the state machine follows now.
  void note_controlword();
  void follow_controlword();
  void enter(Cia402State state);
  void enter_fault(std::uint16_t code);
  void abort_connection(std::uint16_t code);
  void update_statusword();
  double velocity_loop(double reference_mps, double measured_mps, double feedforward_n,
                       double dt_s);
  double ramp_toward_zero(double decel_mps2, double dt_s);
  double limit_force(double force_n);
  double speed_limit_mps() const;

  DriveSettings settings_;
  double increments_per_m_ = 1.0;
  Cia402State state_ = Cia402State::kNotReadyToSwitchOn;
  std::uint16_t previous_controlword_ = 0;
  std::int64_t drive_time_ns_ = 0;  // the drive's own clock: its loop steps
  std::deque<std::pair<std::int64_t, std::uint16_t>>
      arrived_;  // (time, controlword), not followed yet
  std::uint16_t followed_cw_ = 0;
  double integral_n_ = 0.0;  // the PI's integral term
  double ramp_reference_mps_ = 0.0;
  bool ramp_active_ = false;
  double force_n_ = 0.0;
  double measured_velocity_mps_ = 0.0;
  bool torque_limited_ = false;
  bool latched_abort_ = false;  // after abort_connection: the old controlword is not acted on

  OdEntry* controlword_ = nullptr;
  OdEntry* statusword_ = nullptr;
  OdEntry* error_code_ = nullptr;
  OdEntry* abort_connection_option_ = nullptr;
  OdEntry* quick_stop_option_ = nullptr;
  OdEntry* mode_ = nullptr;
  OdEntry* mode_display_ = nullptr;
  OdEntry* position_actual_ = nullptr;
  OdEntry* velocity_actual_ = nullptr;
  OdEntry* velocity_window_ = nullptr;
  OdEntry* target_torque_ = nullptr;
  OdEntry* max_torque_ = nullptr;
  OdEntry* max_profile_velocity_ = nullptr;
  OdEntry* max_motor_speed_ = nullptr;
  OdEntry* rated_torque_ = nullptr;
  OdEntry* torque_actual_ = nullptr;
  OdEntry* profile_deceleration_ = nullptr;
  OdEntry* quick_stop_deceleration_ = nullptr;
  OdEntry* torque_offset_ = nullptr;
  OdEntry* target_velocity_ = nullptr;
};

}  // namespace antisway::crane_sim
