// Real-time setup of the calling thread and a periodic timer on an absolute time grid.
//
// Each setup step returns a result with the errno text instead of failing; apply_rt_settings()
// runs them all and collects warnings, so the daemon can log one clear warning where real-time
// scheduling or memory locking is not permitted, and go on best-effort.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace antisway::rt {

// Outcome of one setup step.
struct RtStepResult {
  std::string step;  // what was tried, e.g. "SCHED_FIFO priority 80"
  int error = 0;     // errno value, 0 on success
  bool ok() const noexcept { return error == 0; }
  // "SCHED_FIFO priority 80: EPERM (Operation not permitted)", or "...: ok".
  std::string message() const;
};

// "EPERM (Operation not permitted)".
std::string errno_text(int error);

// The individual steps, each acting on the calling thread (or, for memory, the process).
RtStepResult lock_memory();                         // mlockall(MCL_CURRENT | MCL_FUTURE)
RtStepResult prefault_stack(std::size_t kib);       // touch `kib` KiB of stack below the caller
RtStepResult set_fifo_priority(int priority);       // SCHED_FIFO, 1..99
RtStepResult pin_to_cpu(int cpu);                   // affinity to one CPU
RtStepResult set_timer_slack_ns(unsigned long ns);  // prctl(PR_SET_TIMERSLACK)

struct RtSettings {
  bool lock_memory = true;               // no page faults in the loop; skip under sanitizers
  std::size_t prefault_stack_kib = 256;  // 0: no pre-fault
  int fifo_priority = 80;                // 0: leave the scheduling policy alone
  int cpu = -1;                          // -1: no pinning
  unsigned long timer_slack_ns = 1;      // 0: leave the slack alone
};

// The system calls behind the steps, replaceable so tests can simulate a system that refuses them.
// Each function returns 0 or an errno value.
struct RtSystem {
  int (*lock_all_memory)();
  int (*prefault_stack)(std::size_t kib);
  int (*set_fifo_priority)(int priority);
  int (*pin_to_cpu)(int cpu);
  int (*set_timer_slack_ns)(unsigned long ns);

  static const RtSystem& real() noexcept;
};

struct RtSetupReport {
  std::vector<RtStepResult> steps;    // every step that was attempted, in order
  std::vector<std::string> warnings;  // one sentence per failed step, e.g.
                                      // "real-time scheduling not permitted (EPERM): running
                                      // best-effort"
  bool realtime_scheduling = false;   // SCHED_FIFO is in effect
  bool memory_locked = false;
  // All warnings joined by "; " for a single log line; empty if there are none.
  std::string one_line() const;
};

// Applies the settings to the calling thread, in the order: lock memory, pre-fault stack, timer
// slack, CPU pinning, SCHED_FIFO. Never throws for a refused step.
RtSetupReport apply_rt_settings(const RtSettings& settings,
                                const RtSystem& system = RtSystem::real());

// ---------------------------------------------------------------------------------------------

// The clock behind PeriodicTimer; tests inject a fake one.
class TickClock {
 public:
  virtual ~TickClock() = default;
  virtual std::int64_t now_ns() noexcept = 0;
  // Returns at or after the absolute time `deadline_ns` (immediately if it has passed).
  virtual void sleep_until_ns(std::int64_t deadline_ns) noexcept = 0;
};

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME), retried on EINTR.
class MonotonicTickClock final : public TickClock {
 public:
  std::int64_t now_ns() noexcept override;
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override;
};
MonotonicTickClock& monotonic_tick_clock() noexcept;

// What to do when a tick starts at or after the following deadline (an overrun).
enum class OverrunPolicy {
  kSkipMissed,  // re-anchor on the latest grid point passed; the periods in between are skipped
  kRunLate,     // keep every period: the missed ticks follow back to back until caught up
};

struct Tick {
  std::uint64_t index = 0;           // grid period of this tick since start (skipped ones count)
  std::int64_t deadline_ns = 0;      // when this tick was due
  std::int64_t woke_ns = 0;          // when the sleep returned
  std::int64_t latency_ns = 0;       // woke - deadline
  std::uint64_t missed_periods = 0;  // whole periods of lateness (> 0: overrun)
  bool overrun() const noexcept { return missed_periods > 0; }
};

// Wakes on a fixed grid first_deadline + k * period; never drifts, whatever the latencies.
class PeriodicTimer {
 public:
  PeriodicTimer(std::int64_t period_ns, TickClock& clock,
                OverrunPolicy policy = OverrunPolicy::kSkipMissed);  // throws on period <= 0

  void start() noexcept;                                   // first deadline: now + period
  void start_at(std::int64_t first_deadline_ns) noexcept;  // explicit grid origin

  // Sleeps until the next deadline (starting the timer if needed) and reports the tick.
  Tick wait() noexcept;

  std::int64_t period_ns() const noexcept { return period_ns_; }
  std::int64_t next_deadline_ns() const noexcept { return next_deadline_ns_; }
  std::uint64_t ticks() const noexcept { return ticks_; }                      // wait() calls
  std::uint64_t overruns() const noexcept { return overruns_; }                // late ticks
  std::uint64_t skipped_periods() const noexcept { return skipped_periods_; }  // kSkipMissed

 private:
  std::int64_t period_ns_;
  TickClock& clock_;
  OverrunPolicy policy_;
  bool started_ = false;
  std::int64_t next_deadline_ns_ = 0;
  std::uint64_t next_index_ = 0;
  std::uint64_t ticks_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t skipped_periods_ = 0;
};

}  // namespace antisway::rt
