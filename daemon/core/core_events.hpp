#pragma once
// Events of the daemon's control logic (state changes, faults, overruns, bus trouble), as plain
// records that the 1 kHz loop can hand to a fixed-capacity queue without allocating or locking.
// A normal-priority thread drains the queue and logs; the loop never waits for it.

#include <cstdint>
#include <type_traits>

namespace antisway::core {

enum class EventKind : std::uint8_t {
  kStateChange,        // from/to are SupervisorState values
  kFault,              // the supervisor entered Fault (reason says why)
  kStopRequest,        // a controlled stop was requested (reason says by whom)
  kOverrun,            // value_a: missed periods, value_b: lateness in ns
  kHeartbeat,          // code: HeartbeatEventKind, node
  kEmcy,               // code: error code, value_a: error register, node
  kNonFiniteForce,     // the scheme produced NaN/Inf: replaced before the bus
  kPlanRejected,       // an MPC plan that failed or was not finite (code: SolveStatus)
  kPlanShifted,        // the RT side runs on the shifted previous plan (value_a: periods)
  kPlanExpired,        // no usable plan for too long (value_a: age in ticks)
  kEstimatorReset,     // the estimate was not finite: restarted from the measurement
  kMalformedFrame,     // code: CAN id
  kSendFailed,         // code: CAN id, value_a: SendResult
  kSetpointSaturated,  // a set-point did not fit its PDO type (clipped)
  kDegraded,           // the loop switched to the open-loop fallback (reason says why)
  kBusState,           // code: drivers::BusState the bus entered
  kBusRecovery,        // a recovery attempt (value_a: attempt number; reason: the outcome)
  kFaultReset,         // the operator's fault reset: accepted or refused (reason)
  kButtonsLost,        // the buttons read released: their source is gone (reason)
  kSendRetried,        // frames kept after ENOBUFS went out a tick later (value_a: frames)
  kJog,                // the bring-up jog started, was refused or ended (code: its id; value_a:
                       // speed m/s, value_b: distance m; reason: what happened)
  kHoist,              // the hoist: code 0 a fault (reason), 1 at a soft limit, 2 left it, 3
                       // enabled; value_a: rope length m, value_b: rope speed m/s
};

const char* to_string(EventKind kind);

struct CoreEvent {
  std::int64_t time_ns = 0;
  EventKind kind = EventKind::kStateChange;
  std::uint8_t node = 0;
  std::uint8_t from = 0, to = 0;  // kStateChange
  std::uint32_t code = 0;
  // A string literal (static storage), or a text the supervisor composed once and never changes
  // (core::OnceTexts, alive as long as the supervisor), so the record stays trivially copyable
  // and the logging thread may read it at any later time.
  const char* reason = "";
  double value_a = 0.0, value_b = 0.0;
};
static_assert(std::is_trivially_copyable_v<CoreEvent>);

// Where the loop puts its events. push() must not block or allocate; false = dropped (full).
class EventSink {
 public:
  virtual ~EventSink() = default;
  virtual bool push(const CoreEvent& event) noexcept = 0;
};

// Adapts any queue with `bool push(const CoreEvent&) noexcept` (rt::SpscQueue) to an EventSink.
template <typename Queue>
class QueueEventSink final : public EventSink {
 public:
  explicit QueueEventSink(Queue& queue) : queue_(queue) {}
  bool push(const CoreEvent& event) noexcept override { return queue_.push(event); }

 private:
  Queue& queue_;
};

// Drops everything (for callers that do not care).
class NullEventSink final : public EventSink {
 public:
  bool push(const CoreEvent&) noexcept override { return true; }
};

}  // namespace antisway::core
