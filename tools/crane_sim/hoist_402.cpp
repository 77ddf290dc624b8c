#include "tools/crane_sim/hoist_402.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tools/crane_sim/cia402_objects.hpp"
#include "tools/crane_sim/cia402_transitions.hpp"

namespace antisway::crane_sim {

using namespace cia402;  // the bit and mode names of cia402_objects.hpp

Hoist402::Hoist402(CanBus& bus, const HoistSettings& s, const NodeIdentity& identity,
                   const NodeCommSettings& comm)
    : SlaveNode(bus, s.node, identity, comm), settings_(s) {
  if (!(s.drum_diameter_m > 0.0) || s.encoder_increments_per_rev == 0 || s.gear_motor_revs == 0 ||
      s.gear_drum_revs == 0 || s.reeving == 0 || s.rated_torque_mnm == 0) {
    throw std::invalid_argument(
        "hoist: drum diameter, encoder increments, gear revolutions, reeving and rated torque "
        "must be > 0");
  }
  if (!(s.min_rope_length_m > 0.0 && s.max_rope_length_m > s.min_rope_length_m &&
        s.initial_rope_length_m >= s.min_rope_length_m &&
        s.initial_rope_length_m <= s.max_rope_length_m)) {
    throw std::invalid_argument(
        "hoist: need 0 < min_rope_length_m <= initial_rope_length_m <= max_rope_length_m");
  }
  if (!(s.min_rope_length_m > end_stop_margin_m())) {
    throw std::invalid_argument("hoist: min_rope_length_m must exceed the end stop margin");
  }
  const double feed_m = std::numbers::pi * s.drum_diameter_m / s.reeving;  // rope per drum rev
  increments_per_m_ = static_cast<double>(s.encoder_increments_per_rev) * s.gear_motor_revs /
                      s.gear_drum_revs / feed_m;
  using T = OdType;
  using A = OdAccess;
  ObjectDictionary& d = od();
  auto mappable = [](OdEntry& e) -> OdEntry& {
    e.pdo_mappable = true;
    return e;
  };
  error_code_ = &mappable(d.add(0x603F, 0, T::kUnsigned16, A::kRo, 0, "error code"));
  controlword_ = &mappable(d.add(0x6040, 0, T::kUnsigned16, A::kRw, 0, "controlword"));
  statusword_ = &mappable(d.add(0x6041, 0, T::kUnsigned16, A::kRo, 0, "statusword"));
  quick_stop_option_ = &d.add(0x605A, 0, T::kInteger16, A::kRw, 2, "quick stop option code");
  quick_stop_option_->allowed = {0, 1, 2, 5, 6};
  mode_ = &mappable(d.add(0x6060, 0, T::kInteger8, A::kRw, kModeCsv, "modes of operation"));
  mode_->allowed = {kModePv, kModeCsv};
  mode_display_ =
      &mappable(d.add(0x6061, 0, T::kInteger8, A::kRo, kModeCsv, "modes of operation display"));
  position_actual_ =
      &mappable(d.add(0x6064, 0, T::kInteger32, A::kRo,
                      position_increments(s.initial_rope_length_m), "position actual value"));
  velocity_actual_ = &mappable(d.add(0x606C, 0, T::kInteger32, A::kRo, 0, "velocity actual value"));
  velocity_window_ =
      &d.add(0x606D, 0, T::kUnsigned16, A::kRw,
             clamp_to(s.velocity_window_mps * increments_per_m_, 0, 0xFFFF), "velocity window");
  rated_torque_ =
      &d.add(0x6076, 0, T::kUnsigned32, A::kRw, s.rated_torque_mnm, "motor rated torque (mNm)");
  rated_torque_->min = 1;
  torque_actual_ = &mappable(d.add(0x6077, 0, T::kInteger16, A::kRo, 0, "torque actual value"));
  d.add(0x607D, 0, T::kUnsigned8, A::kConst, 2, "software position limit: entries");
  d.add(0x607D, 1, T::kInteger32, A::kRo, position_increments(s.min_rope_length_m),
        "min position limit");
  d.add(0x607D, 2, T::kInteger32, A::kRo, position_increments(s.max_rope_length_m),
        "max position limit");
  d.add(0x608F, 0, T::kUnsigned8, A::kConst, 2, "position encoder resolution: entries");
  d.add(0x608F, 1, T::kUnsigned32, A::kRo, s.encoder_increments_per_rev, "encoder increments");
  d.add(0x608F, 2, T::kUnsigned32, A::kRo, 1, "motor revolutions");
  d.add(0x6091, 0, T::kUnsigned8, A::kConst, 2, "gear ratio: entries");
  d.add(0x6091, 1, T::kUnsigned32, A::kRo, s.gear_motor_revs, "motor revolutions");
  d.add(0x6091, 2, T::kUnsigned32, A::kRo, s.gear_drum_revs, "drum revolutions");
  d.add(0x6092, 0, T::kUnsigned8, A::kConst, 2, "feed constant: entries");
  d.add(0x6092, 1, T::kUnsigned32, A::kRo, clamp_to(feed_m * 1e6, 1, 0xFFFFFFFF), "feed (um)");
  d.add(0x6092, 2, T::kUnsigned32, A::kRo, 1, "drum revolutions");
  target_velocity_ = &mappable(d.add(0x60FF, 0, T::kInteger32, A::kRw, 0, "target velocity"));
  d.add(0x6502, 0, T::kUnsigned32, A::kRo, 0x104, "supported drive modes");
  d.add(0x2100, 0, T::kUnsigned8, A::kRo, std::min<std::uint32_t>(s.reeving, 255), "reeving");
  d.add(0x2101, 0, T::kUnsigned32, A::kRo, clamp_to(s.drum_diameter_m * 1e6, 1, 0xFFFFFFFF),
        "drum diameter (um)");

  define_rpdo(1, 1, {0x60400010, 0x60FF0020});
  define_tpdo(1, {0x60410010, 0x606C0020});
  define_tpdo(2, {0x60640020, 0x60770010});
  finish_setup();
  enter(State::kSwitchOnDisabled);  // transition 1
}

std::int64_t Hoist402::position_increments(double rope_length_m) const {
  return clamp_to(static_cast<double>(settings_.reference_position_increments) +
                      (rope_length_m - settings_.rope_length_at_reference_m) * increments_per_m_,
                  INT32_MIN, INT32_MAX);
}

double Hoist402::permille_per_newton() const {
  const double motor_nm_per_n = settings_.drum_diameter_m / 2.0 / settings_.reeving *
                                settings_.gear_drum_revs / settings_.gear_motor_revs;
  return motor_nm_per_n / (static_cast<double>(rated_torque_->value) * 1e-3) * 1000.0;
}

double Hoist402::end_stop_margin_m() const { return sim::end_stop_margin_m(settings_); }

double Hoist402::window_mps() const {
  return static_cast<double>(velocity_window_->value) / increments_per_m_;
}

void Hoist402::enter(State next) {
  if (next == state_) return;
  quick_stop_braked_ = false;
  spdlog::info("hoist node {}: {} -> {}", id(), to_string(state_), to_string(next));
  state_ = next;
  update_statusword();
}

void Hoist402::enter_quick_stop() {
  enter(quick_stop_option_->value == 0 ? State::kSwitchOnDisabled : State::kQuickStopActive);
}

void Hoist402::evaluate_controlword() {
  const auto cw = static_cast<std::uint16_t>(controlword_->value);
  const bool reset_edge = (cw & kCwFaultReset) && !(previous_controlword_ & kCwFaultReset);
  previous_controlword_ = cw;
  if (state_ == State::kFault) {
    if (reset_edge) {  // 15
      error_code_->value = 0;
      send_error_reset();
      enter(State::kSwitchOnDisabled);
    }
    return;
  }
  if (cw & kCwFaultReset) return;
  const Cia402Transitions t = cia402_transitions(state_, cw, quick_stop_option_->value);
  for (int i = 0; i < t.count; ++i) enter(t.to[static_cast<std::size_t>(i)]);
  update_statusword();
}

bool Hoist402::brake_open() const {
  return state_ == State::kOperationEnabled ||
         (state_ == State::kQuickStopActive && !quick_stop_braked_);
}

double Hoist402::speed_reference_mps() const {
  if (state_ != State::kOperationEnabled) return 0.0;
  if (controlword_->value & kCwHalt) return 0.0;
  return static_cast<double>(target_velocity_->value) / increments_per_m_;
}

void Hoist402::before_step(double rope_speed_mps, double ramped_reference_mps) {
  rope_speed_mps_ = rope_speed_mps;
  if (state_ == State::kQuickStopActive && !quick_stop_braked_ && ramped_reference_mps == 0.0 &&
      std::abs(rope_speed_mps) <= window_mps()) {
    const auto option = quick_stop_option_->value;
    if (option == 1 || option == 2) {
      enter(State::kSwitchOnDisabled);  // 12, automatic
    } else {
      quick_stop_braked_ = true;  // 5/6: stays in quick stop active, held by the brake
    }
  }
  update_statusword();
}

void Hoist402::update_feedback(double rope_length_m, double rope_speed_mps, double hoist_force_n) {
  rope_speed_mps_ = rope_speed_mps;
  position_actual_->value = position_increments(reported_rope_m_.value_or(rope_length_m));
  velocity_actual_->value = clamp_to(rope_speed_mps * increments_per_m_, INT32_MIN, INT32_MAX);
  // CiA 402: a positive torque drives the positive direction, paying out; holding the load up
  // is the opposite sense, so the holding torque reads negative.
  torque_actual_->value =
      brake_open() ? clamp_to(-hoist_force_n * permille_per_newton(), -32768, 32767) : 0;
  // Only moving outwards: after a fault reset the master may drive the rope back into range.
  const bool past_max = rope_length_m > settings_.max_rope_length_m && rope_speed_mps > 0.0;
  const bool past_min = rope_length_m < settings_.min_rope_length_m && rope_speed_mps < 0.0;
  if (state_ != State::kFault && (past_max || past_min)) {
    spdlog::warn("hoist node {}: rope length {:.4f} m beyond the end stop [{}, {}] m", id(),
                 rope_length_m, settings_.min_rope_length_m, settings_.max_rope_length_m);
    raise_fault(kHoistEndStopEmcy, error_register::kDeviceProfile);
  }
  update_statusword();
}

void Hoist402::update_statusword() {
  std::uint16_t sw = kSwVoltageEnabled | kSwRemote;
  const bool at_rest = std::abs(rope_speed_mps_) <= window_mps();
  switch (state_) {
    case State::kSwitchOnDisabled:
      sw |= 0x0040;
      break;
    case State::kReadyToSwitchOn:
      sw |= 0x0021;
      break;
    case State::kSwitchedOn:
      sw |= 0x0023;
      break;
    case State::kOperationEnabled: {
      sw |= 0x0027;
      const bool halted = controlword_->value & kCwHalt;
      const double target_mps =
          halted ? 0.0
                 : std::clamp(static_cast<double>(target_velocity_->value) / increments_per_m_,
                              -settings_.drive.max_speed_mps, settings_.drive.max_speed_mps);
      if (std::abs(rope_speed_mps_ - target_mps) <= window_mps()) sw |= kSwTargetReached;
      const auto mode = static_cast<std::int8_t>(mode_->value);
      if (mode == kModeCsv && !halted) sw |= kSwOperationModeSpecific;
      if (mode == kModePv && at_rest) sw |= kSwOperationModeSpecific;
      break;
    }
    case State::kQuickStopActive:
      sw |= 0x0007;
      if (quick_stop_braked_) sw |= kSwTargetReached;
      break;
    case State::kFaultReactionActive:
      sw |= 0x000F;
      break;
    case State::kFault:
      sw |= 0x0008;
      break;
    default:
      break;
  }
  statusword_->value = sw;
}

void Hoist402::raise_fault(std::uint16_t code, std::uint8_t register_bits) {
  send_emcy(code, register_bits);
  enter_fault(code);
}

void Hoist402::enter_fault(std::uint16_t code) {
  error_code_->value = code;
  torque_actual_->value = 0;
  enter(State::kFault);  // the brake closes: fault reaction complete at once
}

void Hoist402::on_rpdo_committed() {
  mode_display_->value = mode_->value;
  evaluate_controlword();
}

void Hoist402::on_rpdo_timeout(unsigned /*rpdo_number*/, std::uint64_t /*now_ns*/) {
  if (state_ == State::kOperationEnabled) {
    enter_quick_stop();
  } else if (state_ == State::kReadyToSwitchOn || state_ == State::kSwitchedOn) {
    enter(State::kSwitchOnDisabled);
  }
}

void Hoist402::on_heartbeat_lost(std::uint64_t /*now_ns*/) {
  raise_fault(0x8130, error_register::kCommunication);
}

void Hoist402::on_reset_application() {
  state_ = State::kNotReadyToSwitchOn;
  previous_controlword_ = 0;
  quick_stop_braked_ = false;
  enter(State::kSwitchOnDisabled);
}

void Hoist402::on_object_written(const OdEntry& entry) {
  if (entry.index == 0x6060) mode_display_->value = entry.value;
  if (entry.index == 0x6040 || entry.index == 0x6060) evaluate_controlword();
}

}  // namespace antisway::crane_sim
