#pragma once
// The simulated hoist drive (node 4 by default, issue 15): a CiA 402 drive in cyclic synchronous
// velocity mode that pays the rope out and hauls it in. Its speed loop and holding brake are
// sim::HoistDrive inside sim::CraneWithHoist; this node is the CANopen side: the dictionary, the
// PDOs, the state machine, and the units the master sees.
//
// Objects (besides the CiA 301 ones of SlaveNode):
//   0x603F error code u16 ro            0x6040 controlword u16 rw (RPDO1)
//   0x6041 statusword u16 ro (TPDO1)    0x605A quick stop option i16 rw {0,1,2,5,6}, default 2
//   0x6060 modes of operation i8 rw {3 PV, 9 CSV}, default 9   0x6061 display i8 ro
//   0x6064 position actual i32 ro (increments, TPDO2)    0x606C velocity actual i32 ro (TPDO1)
//   0x606D velocity window u16 rw (increments/s)          0x6076 motor rated torque u32 rw (mNm)
//   0x6077 torque actual i16 ro (per mille of 0x6076, TPDO2)
//   0x607D software position limit: sub 1 min, sub 2 max (i32 increments, ro): the rope lengths
//          min_rope_length_m / max_rope_length_m in the position scale below
//   0x608F encoder resolution: sub 1 increments, sub 2 motor revolutions (ro)
//   0x6091 gear ratio: sub 1 motor revolutions, sub 2 drum revolutions (ro)
//   0x6092 feed constant: sub 1 rope length per drum revolution in um (pi d / reeving), sub 2 1
//   0x60FF target velocity i32 rw (increments/s, RPDO1)
//   0x6502 supported drive modes u32 ro = 0x104 (PV bit 2, CSV bit 8)
//   0x2100 reeving u8 ro (falls of rope between drum and hook), 0x2101 drum diameter u32 ro (um)
//
// Units (the master uses exactly these):
//   increments_per_metre = encoder_increments_per_rev * gear_motor_revs / gear_drum_revs
//                          * reeving / (pi * drum_diameter_m)
//   rope length l [m] = rope_length_at_reference_m
//                       + (position_actual - reference_position_increments) / increments_per_metre
//   velocity actual = l' * increments_per_metre; positive = rope paying out (lowering: l grows).
//   Target velocity [increments/s] / increments_per_metre is the speed reference in m/s of rope
//   (HoistDrive clamps it to max_speed_mps and ramps it at max_accel_mps2).
//   Torque actual = minus the hoist force F_h on the rope (HoistDrive's output, > 0 holds the
//   payload) referred to the motor: T_motor = -F_h / reeving * drum_diameter_m / 2 *
//   gear_drum_revs / gear_motor_revs, in per mille of 0x6076 (no losses, no drum inertia term).
//   Negative: CiA 402's positive torque drives the positive direction (paying out), and holding
//   the load pulls the other way.
//   Defaults: 4096 increments/rev, gear 20:1, drum 0.2 m, reeving 1: 130 379.7 increments per
//   metre; rated 2 Nm, so 10 kg hanging (98.1 N) reads -245 per mille.
//
// Default PDOs (all synchronous, transmission type of the scenario's communication section,
// default 1 = every SYNC): RPDO1 0x200+id controlword + target velocity; TPDO1 0x180+id
// statusword + velocity actual; TPDO2 0x280+id position actual + torque actual.
//
// State machine: CiA 402's, Drive402's table (cia402_transitions.hpp: the same commands and
// statusword patterns: switch on disabled 0x0250, ready to switch on 0x0231, switched on 0x0233,
// operation enabled 0x0637 at the target (0x1637 with bit 12: in CSV "follows the command", in
// PV "speed 0"), quick stop active 0x0217 (0x0617 once held by the brake, options 5/6), fault
// 0x0218).
// Brake: operation enabled opens it (the drive takes the load over from it); every other state
// closes it: disable voltage, shutdown, switch on, fault (the rope stops at once: a rigid brake).
// Quick stop (controlword xxxx x01x, or an RPDO1 deadline miss): the speed reference goes to 0
// through HoistDrive's ramp (max_accel_mps2), then, with |l'| within the velocity window, the
// brake closes: option 1/2 end in switch on disabled, 5/6 stay in quick stop active (brake
// closed), 0 closes the brake at once. Halt (bit 8): reference 0, the brake stays open. Fault
// reset on the rising edge of bit 7. Lost master heartbeat (0x1016): fault 0x8130, brake closed.
// End stops: after each loop period, a rope length beyond [min_rope_length_m, max_rope_length_m]
// and moving further out is fault 0x8612 (CiA 402 "reference limit"), EMCY with error register
// generic | device profile (0x21), brake closed. The plant's physical stops (where
// sim::HoistingCrane throws) lie end_stop_margin_m() beyond, so the rigid brake always catches the
// rope first.

#include <cstdint>
#include <optional>

#include "drivers/devices/cia402_state.hpp"
#include "tools/crane_sim/slave_side.hpp"
#include "tools/sim/hoist_plant.hpp"

namespace antisway::crane_sim {

// The physical hoist (sim::HoistPlantSettings: rope, end stops, speed loop, drum) and its bus side.
struct HoistSettings : sim::HoistPlantSettings {
  NodeId node = 4;
  std::uint32_t encoder_increments_per_rev = 4096;
  std::uint32_t gear_motor_revs = 20;
  std::uint32_t gear_drum_revs = 1;
  double drum_diameter_m = 0.2;
  std::uint32_t reeving = 1;
  double rope_length_at_reference_m = 1.5;
  std::int32_t reference_position_increments = 0;
  std::uint32_t rated_torque_mnm = 2000;
  double velocity_window_mps = 0.01;
};

inline constexpr std::uint16_t kHoistEndStopEmcy = 0x8612;

class Hoist402 final : public SlaveNode {
 public:
  using State = drivers::cia402::State;
  // Throws std::invalid_argument for bad scaling or limits.
  Hoist402(CanBus& bus, const HoistSettings& settings, const NodeIdentity& identity,
           const NodeCommSettings& comm);

  // Before a loop period: follows the controlword. `ramped_reference_mps` is HoistDrive's ramp.
  // Afterwards brake_open() and speed_reference_mps() are what the plant gets for the period.
  void before_step(double rope_speed_mps, double ramped_reference_mps);
  bool brake_open() const;
  double speed_reference_mps() const;
  // After the period: the actual values; a rope past an end stop and moving outwards faults
  // (EMCY 0x8612). Moving back in range, after a fault reset, is allowed.
  void update_feedback(double rope_length_m, double rope_speed_mps, double hoist_force_n);

  void raise_fault(std::uint16_t code, std::uint8_t register_bits);
  // Fault injection (a slipped or broken encoder): while set, the position actual value reports
  // this rope length whatever the rope does; std::nullopt reports the rope again.
  void set_reported_rope(std::optional<double> rope_length_m) { reported_rope_m_ = rope_length_m; }
  State state() const { return state_; }
  std::uint16_t statusword() const { return static_cast<std::uint16_t>(statusword_->value); }
  double increments_per_metre() const { return increments_per_m_; }
  std::int64_t position_increments(double rope_length_m) const;
  double permille_per_newton() const;
  // How far beyond min/max the plant's physical stops are.
  double end_stop_margin_m() const;
  const HoistSettings& settings() const { return settings_; }

 protected:
  void on_rpdo_committed() override;
  void on_heartbeat_lost(std::uint64_t now_ns) override;
  void on_rpdo_timeout(unsigned rpdo_number, std::uint64_t now_ns) override;
  void on_reset_application() override;
  void on_object_written(const OdEntry& entry) override;

 private:
  void evaluate_controlword();
  void enter(State next);
  void enter_fault(std::uint16_t code);
  void enter_quick_stop();
  void update_statusword();
  double window_mps() const;

  HoistSettings settings_;
  double increments_per_m_ = 1.0;
  State state_ = State::kNotReadyToSwitchOn;
  std::uint16_t previous_controlword_ = 0;
  double rope_speed_mps_ = 0.0;
  bool quick_stop_braked_ = false;         // quick stop active, stopped, brake closed (option 5/6)
  std::optional<double> reported_rope_m_;  // set_reported_rope

  OdEntry* controlword_ = nullptr;
  OdEntry* statusword_ = nullptr;
  OdEntry* error_code_ = nullptr;
  OdEntry* quick_stop_option_ = nullptr;
  OdEntry* mode_ = nullptr;
  OdEntry* mode_display_ = nullptr;
  OdEntry* position_actual_ = nullptr;
  OdEntry* velocity_actual_ = nullptr;
  OdEntry* velocity_window_ = nullptr;
  OdEntry* rated_torque_ = nullptr;
  OdEntry* torque_actual_ = nullptr;
  OdEntry* target_velocity_ = nullptr;
};

}  // namespace antisway::crane_sim
