#include "daemon/core/hoist_axis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

namespace antisway::core {

namespace cia402 = drivers::cia402;
namespace cw = drivers::cia402::controlword;

const char* to_string(HoistState state) {
  switch (state) {
    case HoistState::kOff:
      return "off";
    case HoistState::kEnabling:
      return "enabling";
    case HoistState::kEnabled:
      return "enabled";
    case HoistState::kStopping:
      return "stopping";
    case HoistState::kFault:
      return "fault";
  }
  return "unknown hoist state";
}

namespace {

constexpr const char* kDriveFault = "hoist drive fault (statusword bit 3)";
constexpr const char* kLeftEnabled = "hoist drive left Operation enabled";
constexpr const char* kEnableFailed = "hoist drive did not complete the enable sequence";
constexpr const char* kFeedbackLost =
    "hoist feedback lost (no TPDO1 or TPDO2 for the stale time and as many SYNCs)";
constexpr const char* kNoRope = "hoist enabled but no rope length from it yet (TPDO2)";
constexpr const char* kOutOfRange =
    "rope length implausible (outside the soft limits by more than hoist.rope_length_margin_m)";
constexpr const char* kJumped =
    "rope length implausible (it jumped between two samples by more than the speed allows)";
constexpr const char* kNotANumber = "hoist set-point not a number";

const HoistAxisConfig& checked(const HoistAxisConfig& c) {
  const HoistWatchConfig& w = c.watch;
  if (!(std::isfinite(w.rope_length_margin_m) && w.rope_length_margin_m >= 0.0)) {
    throw std::invalid_argument("hoist axis: watch.rope_length_margin_m must be >= 0");
  }
  if (!(std::isfinite(w.rope_jump_m) && w.rope_jump_m > 0.0)) {
    throw std::invalid_argument("hoist axis: watch.rope_jump_m must be > 0");
  }
  if (!(std::isfinite(c.quick_stop_timeout_s) && c.quick_stop_timeout_s > 0.0)) {
    throw std::invalid_argument("hoist axis: quick_stop_timeout_s must be > 0");
  }
  if (!(std::isfinite(c.stopped_speed_mps) && c.stopped_speed_mps > 0.0)) {
    throw std::invalid_argument("hoist axis: stopped_speed_mps must be > 0");
  }
  return c;
}

std::uint64_t period_ns(const HoistAxisConfig& c) {
  return static_cast<std::uint64_t>(std::max(1.0, std::round(c.reference.period_s * 1e9)));
}

}  // namespace

HoistAxis::HoistAxis(const HoistAxisConfig& config)
    : config_(checked(config)),
      drive_(config.drive),
      reference_(config.reference),
      sequencer_(config.enable),
      status_age_(config.watch.feedback_stale_after_ns, period_ns(config)),
      position_age_(config.watch.feedback_stale_after_ns, period_ns(config)) {}

bool HoistAxis::on_frame(const drivers::CanFrame& frame, std::uint64_t now_ns) {
  switch (drive_.on_frame(frame, now_ns)) {
    case drivers::DriveFrameStatus::kTpdo1:
      status_age_.arrived(drive_.feedback().status_time_ns);
      return true;
    case drivers::DriveFrameStatus::kTpdo2:
      position_age_.arrived(drive_.feedback().position_time_ns);
      new_position_ = true;
      return true;
    case drivers::DriveFrameStatus::kMalformed:
      return true;
    case drivers::DriveFrameStatus::kNotForThisDrive:
      break;
  }
  return false;
}

void HoistAxis::sync_sent() {
  status_age_.sync_sent();
  position_age_.sync_sent();
  ++syncs_;
}

void HoistAxis::start() {
  if (state_ != HoistState::kOff) return;
  sequencer_.reset();
  reference_.reset();
  state_ = HoistState::kEnabling;
}

bool HoistAxis::plausible_length(double l) const {
  const control::HoistReferenceConfig& r = config_.reference;
  const double margin = config_.watch.rope_length_margin_m;
  return std::isfinite(l) && l >= r.rope_length_min_m - margin && l <= r.rope_length_max_m + margin;
}

// The newest rope length: plausible, it is the rope; implausible, the rope keeps its last
// plausible value, is marked invalid, and the hoist faults (latched until a fault reset).
void HoistAxis::take_position() {
  if (!new_position_) return;
  new_position_ = false;
  const double l = drive_.feedback().rope_length_m;
  const control::HoistReferenceConfig& r = config_.reference;
  const char* implausible = nullptr;
  if (!plausible_length(l)) {
    implausible = kOutOfRange;
  } else if (have_previous_) {
    const auto syncs = static_cast<double>(std::max<std::uint64_t>(1, syncs_ - syncs_at_previous_));
    const double allowed = r.speed_max_mps * r.period_s * syncs + config_.watch.rope_jump_m;
    if (std::abs(l - previous_length_m_) > allowed) implausible = kJumped;
  }
  if (implausible) {
    if (!rope_implausible_) implausible_reason_ = implausible;
    rope_implausible_ = true;
    rope_.valid = false;
    return;
  }
  previous_length_m_ = l;
  syncs_at_previous_ = syncs_;
  have_previous_ = true;
  if (rope_implausible_) return;  // latched: the rope stays invalid until the fault reset
  rope_ = {true, l, drive_.feedback().rope_speed_mps};
}

// What is wrong with the enabled hoist, or nullptr.
const char* HoistAxis::check(std::int64_t now_ns) {
  const drivers::HoistFeedback& fb = drive_.feedback();
  const auto now = static_cast<std::uint64_t>(now_ns);
  if (rope_implausible_) return implausible_reason_;
  if (fb.have_status && fb.fault) return kDriveFault;
  if (status_age_.stale(now) || position_age_.stale(now)) return kFeedbackLost;
  if (fb.state != cia402::State::kOperationEnabled) return kLeftEnabled;
  if (!rope_.valid) return kNoRope;
  return nullptr;
}

// The drive's quick stop until the rope stands or the time is up, then disable voltage.
std::uint16_t HoistAxis::stopping_controlword(const HoistInputs& in) {
  const drivers::HoistFeedback& fb = drive_.feedback();
  const bool stopping_state =
      fb.state == cia402::State::kOperationEnabled || fb.state == cia402::State::kQuickStopActive;
  const bool timed_out =
      static_cast<double>(in.now_ns - stop_since_ns_) * 1e-9 >= config_.quick_stop_timeout_s;
  const bool stood = std::abs(fb.rope_speed_mps) < config_.stopped_speed_mps &&
                     fb.state == cia402::State::kQuickStopActive;
  if (fb.fault || !stopping_state || timed_out || stood ||
      status_age_.stale(static_cast<std::uint64_t>(in.now_ns))) {
    state_ = HoistState::kFault;
    return cw::kDisableVoltage;
  }
  return cw::kQuickStop;
}

HoistOutput HoistAxis::tick(const HoistInputs& in) {
  HoistOutput out;
  out.state = state_;
  if (state_ == HoistState::kOff) return out;
  take_position();
  out.cyclic = true;
  const drivers::HoistFeedback& fb = drive_.feedback();
  std::uint16_t controlword = cw::kDisableVoltage;
  double speed_mps = 0.0;
  const char* fault_reason = nullptr;
  switch (state_) {
    case HoistState::kOff:
      break;
    case HoistState::kEnabling: {
      if (rope_implausible_) {
        fault_reason = implausible_reason_;
        break;
      }
      const cia402::EnableSequencer::Step s =
          sequencer_.next(in.now_ns, fb.have_status ? std::optional(fb.statusword) : std::nullopt);
      controlword = s.controlword;
      if (s.progress == cia402::EnableSequencer::Progress::kOperationEnabled) {
        if (!rope_.valid) {
          fault_reason = kNoRope;
        } else {
          state_ = HoistState::kEnabled;
          reference_.reset();
        }
      } else if (s.progress == cia402::EnableSequencer::Progress::kFailed) {
        fault_reason = kEnableFailed;
      }
      break;
    }
    case HoistState::kEnabled: {
      fault_reason = check(in.now_ns);
      if (fault_reason) break;
      const control::HoistCommand command = in.hold ? control::HoistCommand::kNone : in.command;
      speed_mps = reference_.step(command, rope_.length_m, in.periods);
      controlword = cw::kEnableOperation;
      break;
    }
    case HoistState::kStopping:
      controlword = stopping_controlword(in);
      break;
    case HoistState::kFault:
      break;
  }
  if (fault_reason) {
    last_fault_ = fault_reason;
    out.fault_reason = fault_reason;
    reference_.reset();
    speed_mps = 0.0;
    const bool enabled = fb.have_status && !fb.fault &&
                         fb.state == cia402::State::kOperationEnabled &&
                         !status_age_.stale(static_cast<std::uint64_t>(in.now_ns));
    if (enabled) {
      state_ = HoistState::kStopping;
      stop_since_ns_ = in.now_ns;
      controlword = cw::kQuickStop;
    } else {
      state_ = HoistState::kFault;
      controlword = cw::kDisableVoltage;
    }
  }
  if (drive_.encode_rpdo1(controlword, speed_mps, out.rpdo1) ==
      drivers::CommandStatus::kNotANumber) {
    // Not reached with a finite reference; a NaN must never reach the bus.
    drive_.encode_rpdo1(cw::kQuickStop, 0.0, out.rpdo1);
    if (!out.fault_reason) {
      out.fault_reason = last_fault_ = kNotANumber;
      state_ = HoistState::kStopping;
      stop_since_ns_ = in.now_ns;
    }
    speed_mps = 0.0;
  }
  out.reference_mps = speed_mps;
  out.state = state_;
  out.limit = reference_.limit();
  out.limit_changed = out.limit != limit_;
  limit_ = out.limit;
  return out;
}

const char* HoistAxis::reset_refusal(std::int64_t now_ns) const {
  if (state_ != HoistState::kFault) return nullptr;  // nothing of the hoist's to reset
  const drivers::HoistFeedback& fb = drive_.feedback();
  const auto now = static_cast<std::uint64_t>(now_ns);
  if (!fb.have_status || status_age_.stale(now) || !fb.have_position || position_age_.stale(now)) {
    return "the hoist drive does not answer (no TPDO1 or TPDO2)";
  }
  if (!plausible_length(fb.rope_length_m)) {
    return "the rope length is still implausible (outside the soft limits)";
  }
  return nullptr;
}

bool HoistAxis::fault_reset(std::int64_t now_ns, const char*& refused_reason) {
  if (state_ != HoistState::kFault) {
    refused_reason = "the hoist is not in fault";
    return false;
  }
  if (const char* refused = reset_refusal(now_ns)) {
    refused_reason = refused;
    return false;
  }
  rope_implausible_ = false;
  implausible_reason_ = nullptr;
  have_previous_ = false;
  new_position_ = true;  // the present length becomes the rope again at the next tick
  sequencer_.reset();
  reference_.reset();
  state_ = HoistState::kEnabling;
  return true;
}

}  // namespace antisway::core
