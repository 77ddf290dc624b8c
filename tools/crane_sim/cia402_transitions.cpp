#include "tools/crane_sim/cia402_transitions.hpp"

namespace antisway::crane_sim {

Cia402Transitions cia402_transitions(drivers::cia402::State from, std::uint16_t cw,
                                     std::int64_t quick_stop_option) {
  using S = drivers::cia402::State;
  Cia402Transitions t;
  auto go = [&t](S s) { t.to[static_cast<std::size_t>(t.count++)] = s; };
  const bool disable_voltage = !(cw & 0x0002);
  const bool quick_stop = !disable_voltage && !(cw & 0x0004);  // bit 2 active low
  const bool shutdown = (cw & 0x07) == 0x06;
  const bool switch_on = (cw & 0x0F) == 0x07;
  const bool enable_operation = (cw & 0x0F) == 0x0F;
  switch (from) {
    case S::kSwitchOnDisabled:
      if (shutdown) go(S::kReadyToSwitchOn);  // 2
      break;
    case S::kReadyToSwitchOn:
      if (disable_voltage || quick_stop) {
        go(S::kSwitchOnDisabled);  // 7
      } else if (switch_on) {
        go(S::kSwitchedOn);  // 3
      } else if (enable_operation) {
        go(S::kSwitchedOn);  // 3 + 4
        go(S::kOperationEnabled);
      }
      break;
    case S::kSwitchedOn:
      if (disable_voltage || quick_stop) {
        go(S::kSwitchOnDisabled);  // 10
      } else if (shutdown) {
        go(S::kReadyToSwitchOn);  // 6
      } else if (enable_operation) {
        go(S::kOperationEnabled);  // 4
      }
      break;
    case S::kOperationEnabled:
      if (disable_voltage) {
        go(S::kSwitchOnDisabled);  // 9
      } else if (quick_stop) {
        go(quick_stop_option == 0 ? S::kSwitchOnDisabled : S::kQuickStopActive);  // 11
      } else if (shutdown) {
        go(S::kReadyToSwitchOn);  // 8
      } else if (switch_on) {
        go(S::kSwitchedOn);  // 5
      }
      break;
    case S::kQuickStopActive:
      if (disable_voltage) {
        go(S::kSwitchOnDisabled);  // 12
      } else if (enable_operation && quick_stop_option >= 5) {
        go(S::kOperationEnabled);  // 16
      }
      break;
    default:
      break;
  }
  return t;
}

}  // namespace antisway::crane_sim
