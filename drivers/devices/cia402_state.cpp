#include "drivers/devices/cia402_state.hpp"

#include <stdexcept>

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
    case EnableSequencer::Progress::kFaultPersists:
      return "fault persists after fault resets";
  }
  return "unknown progress";
}

EnableSequencer::EnableSequencer(const Options& options) : options_(options) {
  if (options.fault_reset_low_cycles == 0 || options.fault_reset_high_cycles == 0) {
    throw std::invalid_argument(
        "CiA 402 enable sequencer: fault reset low and high cycles must be at least 1");
  }
}

void EnableSequencer::reset() {
  fault_resets_ = 0;
  phase_cycles_ = 0;
  reset_high_ = false;
}

// Bit 7 low for fault_reset_low_cycles, then high for fault_reset_high_cycles (one edge), and
// again, until max_fault_resets edges were sent.
std::uint16_t EnableSequencer::fault_step() {
  if (!reset_high_) {
    if (phase_cycles_ < options_.fault_reset_low_cycles) {
      ++phase_cycles_;
      return controlword::kDisableVoltage;
    }
    if (fault_resets_ >= options_.max_fault_resets) return controlword::kDisableVoltage;
    reset_high_ = true;
    phase_cycles_ = 1;
    ++fault_resets_;
    return controlword::kFaultReset;
  }
  if (phase_cycles_ < options_.fault_reset_high_cycles) {
    ++phase_cycles_;
    return controlword::kFaultReset;
  }
  reset_high_ = false;
  phase_cycles_ = 1;
  return controlword::kDisableVoltage;
}

EnableSequencer::Step EnableSequencer::next(std::uint16_t sw) {
  const State state = decode_state(sw);
  Progress progress = Progress::kInProgress;
  std::uint16_t cw = controlword::kDisableVoltage;
  if (state != State::kFault) reset_high_ = false;
  switch (state) {
    case State::kNotReadyToSwitchOn:
    case State::kUnknown:
      cw = controlword::kDisableVoltage;
      break;
    case State::kSwitchOnDisabled:
      cw = controlword::kShutdown;
      break;
    case State::kReadyToSwitchOn:
      cw = controlword::kSwitchOn;
      break;
    case State::kSwitchedOn:
    case State::kOperationEnabled:
      cw = controlword::kEnableOperation;
      if (state == State::kOperationEnabled) {
        progress = Progress::kOperationEnabled;
        fault_resets_ = 0;
      }
      break;
    case State::kQuickStopActive:
      // Transition 12 to Switch on disabled, then the normal path: transition 16 straight back
      // is optional in CiA 402 and not every drive has it.
      cw = controlword::kDisableVoltage;
      break;
    case State::kFaultReactionActive:
      // Bit 7 low while the drive reacts, so the first reset in Fault is already an edge.
      if (phase_cycles_ < options_.fault_reset_low_cycles) ++phase_cycles_;
      cw = controlword::kDisableVoltage;
      break;
    case State::kFault:
      cw = fault_step();
      if (!reset_high_ && fault_resets_ >= options_.max_fault_resets &&
          phase_cycles_ >= options_.fault_reset_low_cycles) {
        progress = Progress::kFaultPersists;
      }
      break;
  }
  if (state != State::kFault && state != State::kFaultReactionActive) phase_cycles_ = 0;
  last_cw_ = with_halt(cw, halt_);
  return {last_cw_, state, progress};
}

}  // namespace antisway::drivers::cia402
