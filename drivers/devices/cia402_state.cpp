#include "drivers/devices/cia402_state.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace antisway::drivers::cia402 {

const char* to_string(State state) {
  switch (state) {
    case State::kNotReadyToSwitchOn:
      return "Not ready to switch on";
    case State::kSwitchOnDisabled:
      return "Switch on disabled";
    case State::kReadyToSwitchOn:
      return "Ready to switch on";
    case State::kSwitchedOn:
      return "Switched on";
    case State::kOperationEnabled:
      return "Operation enabled";
    case State::kQuickStopActive:
      return "Quick stop active";
    case State::kFaultReactionActive:
      return "Fault reaction active";
    case State::kFault:
      return "Fault";
    case State::kUnknown:
      return "unknown CiA 402 state";
  }
  return "unknown CiA 402 state";
}

State decode_state(std::uint16_t sw) {
  switch (sw & 0x4Fu) {
    case 0x00:
      return State::kNotReadyToSwitchOn;
    case 0x40:
      return State::kSwitchOnDisabled;
    case 0x0F:
      return State::kFaultReactionActive;
    case 0x08:
      return State::kFault;
    default:
      break;
  }
  switch (sw & 0x6Fu) {
    case 0x21:
      return State::kReadyToSwitchOn;
    case 0x23:
      return State::kSwitchedOn;
    case 0x27:
      return State::kOperationEnabled;
    case 0x07:
      return State::kQuickStopActive;
    default:
      return State::kUnknown;
  }
}

const char* to_string(EnableSequencer::Progress progress) {
  switch (progress) {
    case EnableSequencer::Progress::kInProgress:
      return "in progress";
    case EnableSequencer::Progress::kOperationEnabled:
      return "operation enabled";
    case EnableSequencer::Progress::kFailed:
      return "failed";
  }
  return "unknown progress";
}

int format_statusword(char* out, std::size_t size, std::optional<std::uint16_t> sw) {
  if (!sw) return std::snprintf(out, size, "no statusword received");
  return std::snprintf(out, size, "last statusword 0x%04X '%s'", static_cast<unsigned>(*sw),
                       to_string(decode_state(*sw)));
}

int format_failure(char* out, std::size_t size, const EnableSequencer::Failure& f,
                   unsigned max_fault_resets) {
  char last[64];
  format_statusword(last, sizeof last, f.statusword);
  using Kind = EnableSequencer::Failure::Kind;
  switch (f.kind) {
    case Kind::kNone:
      return std::snprintf(out, size, "drive enable sequence has not failed");
    case Kind::kStepTimeout:
    case Kind::kSequenceTimeout:
      return std::snprintf(out, size, "drive did not reach '%s' within %g s (%s)",
                           to_string(f.awaited), f.timeout_s, last);
    case Kind::kFaultPersists:
      return std::snprintf(out, size,
                           "drive did not leave 'Fault' within %g s of fault reset %u of %u (%s)",
                           f.timeout_s, f.fault_resets, max_fault_resets, last);
  }
  return std::snprintf(out, size, "drive enable sequence failed (%s)", last);
}

namespace {

std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

void require_positive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("CiA 402 enable sequencer: ") + name +
                                " must be a positive number of seconds");
  }
}

}  // namespace

EnableSequencer::EnableSequencer(const Options& options) : options_(options) {
  require_positive(options.step_timeout_s, "step_timeout_s");
  require_positive(options.sequence_timeout_s, "sequence_timeout_s");
  require_positive(options.fault_reset_low_s, "fault_reset_low_s");
  require_positive(options.fault_reset_timeout_s, "fault_reset_timeout_s");
  if (options.max_fault_resets == 0) {
    throw std::invalid_argument("CiA 402 enable sequencer: max_fault_resets must be at least 1");
  }
}

void EnableSequencer::reset() {
  started_ = false;
  have_state_ = false;
  state_ = State::kUnknown;
  last_sw_.reset();
  fault_resets_ = 0;
  failure_ = {};
}

void EnableSequencer::fail(Failure::Kind kind, State awaited, double timeout_s) {
  failure_.kind = kind;
  failure_.awaited = awaited;
  failure_.timeout_s = timeout_s;
  failure_.statusword = last_sw_;
  failure_.fault_resets = fault_resets_;
}

// In Fault: bit 7 low for fault_reset_low_s, then high until the drive leaves Fault (the caller
// sees that: this is not called then) or fault_reset_timeout_s passed, then low again.
std::uint16_t EnableSequencer::fault_step(std::int64_t now_ns) {
  const std::int64_t at_level_ns = now_ns - level_since_ns_;
  if (bit7_high_) {
    if (at_level_ns < to_ns(options_.fault_reset_timeout_s)) return controlword::kFaultReset;
    if (fault_resets_ >= options_.max_fault_resets) {
      fail(Failure::Kind::kFaultPersists, State::kSwitchOnDisabled, options_.fault_reset_timeout_s);
    }
    return controlword::kDisableVoltage;
  }
  if (at_level_ns >= to_ns(options_.fault_reset_low_s)) {
    ++fault_resets_;
    return controlword::kFaultReset;
  }
  return controlword::kDisableVoltage;
}

EnableSequencer::Step EnableSequencer::next(std::int64_t now_ns, std::optional<std::uint16_t> sw) {
  if (!started_) {
    started_ = true;
    started_ns_ = now_ns;
    bit7_high_ = false;
    level_since_ns_ = now_ns;
  }
  if (sw) {
    last_sw_ = sw;
  } else {
    sw = last_sw_;  // nothing new: the drive's latest is still the one seen
  }
  if (failure_.kind != Failure::Kind::kNone) {
    last_cw_ = with_halt(controlword::kDisableVoltage, halt_);
    return {last_cw_, state_, Progress::kFailed};
  }
  Progress progress = Progress::kInProgress;
  std::uint16_t cw = controlword::kDisableVoltage;
  State awaited = State::kSwitchOnDisabled;  // what the command of this step leads to
  const State state = sw ? decode_state(*sw) : State::kUnknown;
  if (sw && (!have_state_ || state != state_)) {
    have_state_ = true;
    state_since_ns_ = now_ns;
  }
  if (sw) state_ = state;
  if (sw) {
    switch (state) {
      case State::kNotReadyToSwitchOn:  // transition 1 is the drive's own
      case State::kUnknown:
      case State::kQuickStopActive:
        // Transition 12 to Switch on disabled, then the normal path: transition 16 straight back
        // is optional in CiA 402 and not every drive has it.
        cw = controlword::kDisableVoltage;
        break;
      case State::kSwitchOnDisabled:
        cw = controlword::kShutdown;  // transition 2
        awaited = State::kReadyToSwitchOn;
        break;
      case State::kReadyToSwitchOn:
        cw = controlword::kSwitchOn;  // transition 3
        awaited = State::kSwitchedOn;
        break;
      case State::kSwitchedOn:
        cw = controlword::kEnableOperation;  // transition 4
        awaited = State::kOperationEnabled;
        break;
      case State::kOperationEnabled:
        cw = controlword::kEnableOperation;
        progress = Progress::kOperationEnabled;
        fault_resets_ = 0;
        started_ns_ = now_ns;  // a drive that leaves it later starts a new sequence
        break;
      case State::kFaultReactionActive:
        // Bit 7 low while the drive reacts, so the first reset in Fault can be an edge at once.
        cw = controlword::kDisableVoltage;
        awaited = State::kFault;
        break;
      case State::kFault:
        cw = fault_step(now_ns);
        break;
    }
  }
  if (failure_.kind == Failure::Kind::kNone && progress == Progress::kInProgress) {
    if (sw && state != State::kFault &&
        now_ns - state_since_ns_ >= to_ns(options_.step_timeout_s)) {
      fail(Failure::Kind::kStepTimeout, awaited, options_.step_timeout_s);
    } else if (now_ns - started_ns_ >= to_ns(options_.sequence_timeout_s)) {
      fail(Failure::Kind::kSequenceTimeout, State::kOperationEnabled, options_.sequence_timeout_s);
    }
  }
  if (failure_.kind != Failure::Kind::kNone) {
    cw = controlword::kDisableVoltage;
    progress = Progress::kFailed;
  }
  const bool high = (cw & controlword::kFaultReset) != 0;
  if (high != bit7_high_) {
    bit7_high_ = high;
    level_since_ns_ = now_ns;
  }
  last_cw_ = with_halt(cw, halt_);
  return {last_cw_, state, progress};
}

}  // namespace antisway::drivers::cia402
