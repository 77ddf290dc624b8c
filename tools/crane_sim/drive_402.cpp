#include "tools/crane_sim/drive_402.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tools/crane_sim/cia402_transitions.hpp"

namespace antisway::crane_sim {

using namespace cia402;  // the bit and mode names of cia402_objects.hpp

Drive402::Drive402(CanBus& bus, const DriveSettings& s, const NodeIdentity& identity,
                   const NodeCommSettings& comm)
    : SlaveNode(bus, s.node, identity, comm), settings_(s) {
  if (!(s.wheel_radius_m > 0.0) || s.encoder_increments_per_rev == 0 || s.gear_motor_revs == 0 ||
      s.gear_shaft_revs == 0 || s.rated_torque_mnm == 0) {
    throw std::invalid_argument(
        "drive: wheel radius, encoder increments, gear revolutions and rated torque must be > 0");
  }
  const double feed_m = 2.0 * std::numbers::pi * s.wheel_radius_m;
  increments_per_m_ = static_cast<double>(s.encoder_increments_per_rev) * s.gear_motor_revs /
                      s.gear_shaft_revs / feed_m;
  using T = OdType;
  using A = OdAccess;
  ObjectDictionary& d = od();
  auto mappable = [](OdEntry& e) -> OdEntry& {
    e.pdo_mappable = true;
    return e;
  };
  abort_connection_option_ =
      &d.add(0x6007, 0, T::kInteger16, A::kRw, 3, "abort connection option code");
  abort_connection_option_->allowed = {0, 1, 2, 3};
  error_code_ = &mappable(d.add(0x603F, 0, T::kUnsigned16, A::kRo, 0, "error code"));
  controlword_ = &mappable(d.add(0x6040, 0, T::kUnsigned16, A::kRw, 0, "controlword"));
  statusword_ = &mappable(d.add(0x6041, 0, T::kUnsigned16, A::kRo, 0, "statusword"));
  quick_stop_option_ = &d.add(0x605A, 0, T::kInteger16, A::kRw, 2, "quick stop option code");
  quick_stop_option_->allowed = {0, 1, 2, 5, 6};
  d.add(0x605D, 0, T::kInteger16, A::kRw, 1, "halt option code").allowed = {1};
  d.add(0x605E, 0, T::kInteger16, A::kRw, 0, "fault reaction option code").allowed = {0};
  mode_ = &mappable(d.add(0x6060, 0, T::kInteger8, A::kRw, s.initial_mode, "modes of operation"));
  mode_->allowed = {0, kModeCsv, kModeCst};
  mode_display_ = &mappable(
      d.add(0x6061, 0, T::kInteger8, A::kRo, s.initial_mode, "modes of operation display"));
  position_actual_ = &mappable(d.add(0x6064, 0, T::kInteger32, A::kRo, 0, "position actual value"));
  velocity_actual_ = &mappable(d.add(0x606C, 0, T::kInteger32, A::kRo, 0, "velocity actual value"));
  velocity_window_ =
      &d.add(0x606D, 0, T::kUnsigned16, A::kRw,
             clamp_to(s.velocity_window_mps * increments_per_m_, 0, 0xFFFF), "velocity window");
  target_torque_ = &mappable(d.add(0x6071, 0, T::kInteger16, A::kRw, 0, "target torque"));
  max_torque_ = &d.add(0x6072, 0, T::kUnsigned16, A::kRw, s.max_torque_permille, "max torque");
  max_profile_velocity_ =
      &d.add(0x607F, 0, T::kUnsigned32, A::kRw,
             clamp_to(s.max_profile_velocity_mps * increments_per_m_, 0, 0xFFFFFFFF),
             "max profile velocity");
  max_motor_speed_ =
      &d.add(0x6080, 0, T::kUnsigned32, A::kRw, s.max_motor_speed_rpm, "max motor speed (rpm)");
  rated_torque_ =
      &d.add(0x6076, 0, T::kUnsigned32, A::kRw, s.rated_torque_mnm, "motor rated torque (mNm)");
  rated_torque_->min = 1;
  torque_actual_ = &mappable(d.add(0x6077, 0, T::kInteger16, A::kRo, 0, "torque actual value"));
  profile_deceleration_ =
      &d.add(0x6084, 0, T::kUnsigned32, A::kRw,
             clamp_to(s.profile_deceleration_mps2 * increments_per_m_, 1, 0xFFFFFFFF),
             "profile deceleration");
  profile_deceleration_->min = 1;
  quick_stop_deceleration_ =
      &d.add(0x6085, 0, T::kUnsigned32, A::kRw,
             clamp_to(s.quick_stop_deceleration_mps2 * increments_per_m_, 1, 0xFFFFFFFF),
             "quick stop deceleration");
  quick_stop_deceleration_->min = 1;
  d.add(0x608F, 0, T::kUnsigned8, A::kConst, 2, "position encoder resolution: entries");
  d.add(0x608F, 1, T::kUnsigned32, A::kRo, s.encoder_increments_per_rev, "encoder increments");
  d.add(0x608F, 2, T::kUnsigned32, A::kRo, 1, "motor revolutions");
  d.add(0x6091, 0, T::kUnsigned8, A::kConst, 2, "gear ratio: entries");
  d.add(0x6091, 1, T::kUnsigned32, A::kRo, s.gear_motor_revs, "motor revolutions");
  d.add(0x6091, 2, T::kUnsigned32, A::kRo, s.gear_shaft_revs, "shaft revolutions");
  d.add(0x6092, 0, T::kUnsigned8, A::kConst, 2, "feed constant: entries");
  d.add(0x6092, 1, T::kUnsigned32, A::kRo, clamp_to(feed_m * 1e6, 1, 0xFFFFFFFF), "feed (um)");
  d.add(0x6092, 2, T::kUnsigned32, A::kRo, 1, "shaft revolutions");
  torque_offset_ = &mappable(d.add(0x60B2, 0, T::kInteger16, A::kRw, 0, "torque offset"));
  target_velocity_ = &mappable(d.add(0x60FF, 0, T::kInteger32, A::kRw, 0, "target velocity"));
  d.add(0x6502, 0, T::kUnsigned32, A::kRo, 0x300, "supported drive modes");

  define_rpdo(1, 1, {0x60400010, 0x60710010});
  define_tpdo(1, {0x60410010, 0x606C0020});
  define_tpdo(2, {0x60640020, 0x60770010});
  if (s.extra_default_pdos) {
    constexpr std::uint8_t kEventDriven = 255;
    define_rpdo(2, kEventDriven, {0x60400010, 0x60600008});
    define_rpdo(3, kEventDriven, {0x60400010, 0x60FF0020});
    define_rpdo(4, kEventDriven, {0x60400010, 0x60710010});
    define_tpdo(3, {0x60410010, 0x60640020});
    define_tpdo(4, {0x60410010, 0x606C0020});
  }
  finish_setup();
  enter(Cia402State::kSwitchOnDisabled);  // transition 1, automatic after initialisation
}

double Drive402::newton_per_permille() const {
  const double rated_nm = static_cast<double>(rated_torque_->value) * 1e-3;
  return rated_nm * 1e-3 * settings_.gear_motor_revs / settings_.gear_shaft_revs /
         settings_.wheel_radius_m;
}

void Drive402::enter(Cia402State next) {
  if (next == state_) return;
  if (next == Cia402State::kOperationEnabled) {
    integral_n_ = 0.0;
    ramp_active_ = false;
  }
  if (next == Cia402State::kQuickStopActive) {
    ramp_active_ = true;
    ramp_reference_mps_ = measured_velocity_mps_;
  }
  spdlog::info("drive node {}: {} -> {}", id(), to_string(state_), to_string(next));
  state_ = next;
  update_statusword();
}

void Drive402::note_controlword() {
  const auto cw = static_cast<std::uint16_t>(controlword_->value);
  if (settings_.never_answers) return;
  if (!(settings_.answer_delay_s > 0.0)) {
    followed_cw_ = cw;
    return;
  }
  if (arrived_.empty() ? cw != followed_cw_ : cw != arrived_.back().second) {
    arrived_.emplace_back(drive_time_ns_, cw);
  }
}

void Drive402::follow_controlword() {
  const std::int64_t delay_ns = std::llround(settings_.answer_delay_s * 1e9);
  while (!arrived_.empty() && arrived_.front().first + delay_ns <= drive_time_ns_) {
    followed_cw_ = arrived_.front().second;
    arrived_.pop_front();
  }
}

void Drive402::evaluate_controlword() {
  if (latched_abort_) return;  // until the master sends a controlword again
  const std::uint16_t cw = followed_cw_;
  const bool reset_edge = (cw & kCwFaultReset) && !(previous_controlword_ & kCwFaultReset);
  previous_controlword_ = cw;
  if (state_ == Cia402State::kFault || state_ == Cia402State::kFaultReactionActive) {
    if (reset_edge && state_ == Cia402State::kFault) {  // transition 15
      error_code_->value = 0;
      send_error_reset();
      enter(Cia402State::kSwitchOnDisabled);
    }
    return;
  }
  if (cw & kCwFaultReset) return;  // bit 7 set: no device control command (CiA 402 table)
  const Cia402Transitions t = cia402_transitions(state_, cw, quick_stop_option_->value);
  for (int i = 0; i < t.count; ++i) enter(t.to[static_cast<std::size_t>(i)]);
  update_statusword();
}

void Drive402::update_statusword() {
  std::uint16_t sw = kSwVoltageEnabled | kSwRemote;
  const std::uint16_t cw = followed_cw_;
  const bool halted = cw & kCwHalt;
  const double window_mps = static_cast<double>(velocity_window_->value) / increments_per_m_;
  const bool at_rest = std::abs(measured_velocity_mps_) <= window_mps;
  const auto mode = static_cast<std::int8_t>(mode_->value);
  switch (state_) {
    case Cia402State::kNotReadyToSwitchOn:
      break;
    case Cia402State::kSwitchOnDisabled:
      sw |= 0x0040;
      break;
    case Cia402State::kReadyToSwitchOn:
      sw |= 0x0021;
      break;
    case Cia402State::kSwitchedOn:
      sw |= 0x0023;
      break;
    case Cia402State::kOperationEnabled: {
      sw |= 0x0027;
      bool reached = false;
      if (halted) {
        reached = at_rest;
      } else if (mode == kModeCsv) {
        const double target_mps = static_cast<double>(target_velocity_->value) / increments_per_m_;
        reached = std::abs(measured_velocity_mps_ - target_mps) <= window_mps;
      } else if (mode == kModeCst) {
        reached = !torque_limited_;
      }
      if (reached) sw |= kSwTargetReached;
      if (!halted && (mode == kModeCsv || mode == kModeCst)) {
        sw |= kSwOperationModeSpecific;
      }
      break;
    }
    case Cia402State::kQuickStopActive:
      sw |= 0x0007;
      if (at_rest && ramp_reference_mps_ == 0.0) sw |= kSwTargetReached;
      break;
    case Cia402State::kFaultReactionActive:
      sw |= 0x000F;
      break;
    case Cia402State::kFault:
      sw |= 0x0008;
      break;
    case Cia402State::kUnknown:  // the master's name for a statusword it cannot decode
      break;
  }
  if (torque_limited_ &&
      (state_ == Cia402State::kOperationEnabled || state_ == Cia402State::kQuickStopActive)) {
    sw |= kSwInternalLimit;
  }
  statusword_->value = sw;
}

double Drive402::limit_force(double force_n) {
  const double limit_n = static_cast<double>(max_torque_->value) * newton_per_permille();
  torque_limited_ = std::abs(force_n) > limit_n;
  return std::clamp(force_n, -limit_n, limit_n);
}

double Drive402::speed_limit_mps() const {
  const double profile_mps = static_cast<double>(max_profile_velocity_->value) / increments_per_m_;
  // rpm of the motor -> revolutions of the wheel per second -> metres per second.
  const double motor_mps = static_cast<double>(max_motor_speed_->value) / 60.0 *
                           settings_.gear_shaft_revs / settings_.gear_motor_revs * 2.0 *
                           std::numbers::pi * settings_.wheel_radius_m;
  return std::min(profile_mps, motor_mps);
}

double Drive402::velocity_loop(double reference_mps, double measured_mps, double feedforward_n,
                               double dt_s) {
  const double error = reference_mps - measured_mps;
  const double kp = settings_.velocity_kp_n_per_mps;
  const double unlimited = feedforward_n + kp * error + integral_n_;
  const double limited = limit_force(unlimited);
  // Conditional integration: not while the limit holds the output and the error pushes on.
  const bool winding_up = limited != unlimited && (error > 0) == (unlimited > 0);
  if (!winding_up) integral_n_ += kp / settings_.velocity_ti_s * error * dt_s;
  return limited;
}

double Drive402::ramp_toward_zero(double decel_mps2, double dt_s) {
  if (!ramp_active_) {
    ramp_active_ = true;
    ramp_reference_mps_ = measured_velocity_mps_;
  }
  const double step = decel_mps2 * dt_s;
  if (std::abs(ramp_reference_mps_) <= step) {
    ramp_reference_mps_ = 0.0;
  } else {
    ramp_reference_mps_ -= std::copysign(step, ramp_reference_mps_);
  }
  return ramp_reference_mps_;
}

double Drive402::compute_force_n(const sim::SensorReadings& readings, double dt_s) {
  measured_velocity_mps_ = readings.cart_vel_mps;
  follow_controlword();
  evaluate_controlword();
  const std::uint16_t cw = followed_cw_;
  const double n_per_permille = newton_per_permille();
  double force = 0.0;
  torque_limited_ = false;
  if (state_ == Cia402State::kOperationEnabled) {
    const auto mode = static_cast<std::int8_t>(mode_->value);
    const double offset_n = static_cast<double>(torque_offset_->value) * n_per_permille;
    if (cw & kCwHalt) {
      const double decel = static_cast<double>(profile_deceleration_->value) / increments_per_m_;
      force = velocity_loop(ramp_toward_zero(decel, dt_s), measured_velocity_mps_, 0.0, dt_s);
    } else if (mode == kModeCsv) {
      ramp_active_ = false;
      const double limit_mps = speed_limit_mps();
      const double target_mps = std::clamp(
          static_cast<double>(target_velocity_->value) / increments_per_m_, -limit_mps, limit_mps);
      force = velocity_loop(target_mps, measured_velocity_mps_, offset_n, dt_s);
    } else if (mode == kModeCst) {
      ramp_active_ = false;
      const double limit_mps = speed_limit_mps();
      const double kp = settings_.velocity_kp_n_per_mps;
      const double commanded =
          static_cast<double>(target_torque_->value) * n_per_permille + offset_n;
      // The speed limiter: no more force in the direction of motion than brings v to the limit.
      const double bounded = std::clamp(commanded, kp * (-limit_mps - measured_velocity_mps_),
                                        kp * (limit_mps - measured_velocity_mps_));
      force = limit_force(bounded);
      if (bounded != commanded) torque_limited_ = true;  // statusword bit 11: a limit acts
    }
  } else if (state_ == Cia402State::kQuickStopActive) {
    const double decel = static_cast<double>(quick_stop_deceleration_->value) / increments_per_m_;
    force = velocity_loop(ramp_toward_zero(decel, dt_s), measured_velocity_mps_, 0.0, dt_s);
    const double window_mps = static_cast<double>(velocity_window_->value) / increments_per_m_;
    const bool stopped =
        ramp_reference_mps_ == 0.0 && std::abs(measured_velocity_mps_) <= window_mps;
    const auto option = quick_stop_option_->value;
    if (stopped && (option == 1 || option == 2)) {
      force = 0.0;
      enter(Cia402State::kSwitchOnDisabled);  // 12, automatic
    }
  }
  force_n_ = force;
  torque_actual_->value = clamp_to(force / n_per_permille, -32768, 32767);
  drive_time_ns_ += std::llround(dt_s * 1e9);
  return force;
}

void Drive402::update_feedback(const sim::SensorReadings& readings) {
  measured_velocity_mps_ = readings.cart_vel_mps;
  position_actual_->value = clamp_to(readings.cart_pos_m * increments_per_m_, INT32_MIN, INT32_MAX);
  velocity_actual_->value =
      clamp_to(readings.cart_vel_mps * increments_per_m_, INT32_MIN, INT32_MAX);
  update_statusword();
}

void Drive402::raise_fault(std::uint16_t code, std::uint8_t register_bits) {
  send_emcy(code, register_bits);
  enter_fault(code);
}

void Drive402::enter_fault(std::uint16_t code) {
  error_code_->value = code;
  force_n_ = 0.0;
  torque_actual_->value = 0;
  integral_n_ = 0.0;
  // Fault reaction option 0 (disable drive, motor coasts) completes at once.
  enter(Cia402State::kFault);
  update_statusword();
}

// CiA 402 0x6007: what the drive does when the connection to the master is lost. The node has
// already sent the EMCY (0x8250 RPDO timeout).
void Drive402::abort_connection(std::uint16_t code) {
  switch (abort_connection_option_->value) {
    case 1:  // fault signal
      enter_fault(code);
      break;
    case 2:  // disable voltage command: the motor coasts
      if (state_ != Cia402State::kFault && state_ != Cia402State::kSwitchOnDisabled) {
        enter(Cia402State::kSwitchOnDisabled);
      }
      break;
    case 3:  // quick stop command, as the controlword's (transitions 11, 7, 10)
      if (state_ == Cia402State::kOperationEnabled) {
        enter(quick_stop_option_->value == 0 ? Cia402State::kSwitchOnDisabled
                                             : Cia402State::kQuickStopActive);
      } else if (state_ == Cia402State::kReadyToSwitchOn || state_ == Cia402State::kSwitchedOn) {
        enter(Cia402State::kSwitchOnDisabled);
      }
      break;
    default:  // 0: no action
      break;
  }
  // The controlword that was last received still asks for operation: the drive does not act on
  // it again until the master sends a new one (a quick stop with option 5/6 would otherwise be
  // left at once, transition 16).
  latched_abort_ = abort_connection_option_->value != 0;
}

void Drive402::on_rpdo_committed() {
  latched_abort_ = false;
  mode_display_->value = mode_->value;
  note_controlword();
  evaluate_controlword();
}

void Drive402::on_rpdo_timeout(unsigned /*rpdo_number*/, std::uint64_t /*now_ns*/) {
  abort_connection(0x8250);
}

void Drive402::on_heartbeat_lost(std::uint64_t /*now_ns*/) {
  // The safety net when the daemon dies: stop driving, report why.
  raise_fault(0x8130, error_register::kCommunication);
}

void Drive402::on_reset_application() {
  state_ = Cia402State::kNotReadyToSwitchOn;
  previous_controlword_ = 0;
  arrived_.clear();
  followed_cw_ = 0;
  integral_n_ = 0.0;
  ramp_active_ = false;
  force_n_ = 0.0;
  torque_limited_ = false;
  latched_abort_ = false;
  // The dictionary's defaults are already restored; the state machine passes to switch on
  // disabled by itself (transition 1).
  enter(Cia402State::kSwitchOnDisabled);
}

void Drive402::on_object_written(const OdEntry& entry) {
  if (entry.index == 0x6060) mode_display_->value = entry.value;  // the switch is immediate
  if (entry.index == 0x6040) {
    latched_abort_ = false;
    note_controlword();
  }
  if (entry.index == 0x6040 || entry.index == 0x6060) evaluate_controlword();
}

}  // namespace antisway::crane_sim
