#pragma once
// Watches the CAN controller state and turns its transitions into actions (fault table: "CAN
// error-passive or bus-off: controlled stop if the bus still carries frames, else fault;
// automatic recovery attempt with back-off"). Pure: no I/O, no clock, no allocation; the caller
// passes the time, the bus state and its received-frame count every tick and carries out the
// action.
//
//  - error-active / error-warning: kNone (a warning may be logged by the caller: state_changed()).
//  - entering error-passive: kControlledStop if a frame arrived within traffic_window_s (the
//    controlled stop needs the drive to hear and answer), else kFault. While still passive, a
//    bus that falls silent for traffic_window_s escalates once to kFault.
//  - entering bus-off or down (from any state): kFault; then, while it stays bus-off/down,
//    kAttemptRecovery first_recovery_s after the fault, then after 2x, 4x, ... that interval
//    (each measured from the previous attempt), the interval capped at max_recovery_s.
//  - back to error-active or error-warning after bus-off/down (possibly through error-passive):
//    kRecovered once; the back-off starts from first_recovery_s again next time.
//    Error-passive -> error-active without a bus-off in between gives kNone.
// Every action is returned once, on the update that sees the transition (or the due attempt).
//
// "A frame arrived" is seen as frames_received_total growing between two updates, dated at the
// later update. The first update only takes the count as a baseline (frames counted before the
// watch started are not taken for recent traffic).

#include <cstdint>

#include "drivers/can/can_bus.hpp"

namespace antisway::core {

struct BusWatchConfig {
  double traffic_window_s = 0.02;  // "the bus still carries frames": a frame within this window
  double first_recovery_s = 0.1;   // first recovery attempt this long after bus-off / down
  double max_recovery_s = 5.0;     // back-off doubles from first_recovery_s up to this
};

enum class BusAction : std::uint8_t {
  kNone,
  kControlledStop,
  kFault,
  kAttemptRecovery,
  kRecovered
};
const char* to_string(BusAction action);

class BusWatch {
 public:
  // Throws std::invalid_argument naming the field if a time is not finite and > 0, or
  // max_recovery_s < first_recovery_s.
  explicit BusWatch(const BusWatchConfig& config = {});

  BusAction update(std::int64_t now_ns, drivers::BusState state,
                   std::uint64_t frames_received_total);

  drivers::BusState state() const { return state_; }
  // Attempts since the bus last went bus-off/down (kept after kRecovered until the next time).
  unsigned recovery_attempts() const { return recovery_attempts_; }
  unsigned total_recovery_attempts() const { return total_recovery_attempts_; }
  // A string literal for the action just returned, e.g. "CAN error-passive, bus still carries
  // frames: controlled stop"; for kNone the current state ("CAN error-warning").
  const char* reason() const { return reason_; }
  // Whether the last update saw another state than the one before.
  bool state_changed() const { return state_changed_; }
  // Time of the next recovery attempt while bus-off/down (ns, the caller's clock), else -1.
  std::int64_t next_recovery_ns() const { return off_ ? next_recovery_ns_ : -1; }

 private:
  BusAction on_state(std::int64_t now_ns, drivers::BusState state, bool traffic);

  std::int64_t traffic_window_ns_;
  std::int64_t first_recovery_ns_;
  std::int64_t max_recovery_ns_;

  drivers::BusState state_ = drivers::BusState::kErrorActive;
  bool have_baseline_ = false;
  std::uint64_t frames_seen_ = 0;
  bool have_traffic_ = false;
  std::int64_t last_traffic_ns_ = 0;

  bool off_ = false;               // bus-off / down, recovery attempts running
  bool recovery_pending_ = false;  // went off; kRecovered still to report
  bool passive_faulted_ = false;   // kFault already given for this passive episode
  std::int64_t next_recovery_ns_ = 0;
  std::int64_t recovery_interval_ns_ = 0;
  unsigned recovery_attempts_ = 0;
  unsigned total_recovery_attempts_ = 0;
  const char* reason_ = "CAN error-active";
  bool state_changed_ = false;
};

}  // namespace antisway::core
