#pragma once
// antiswayd's threads around the control logic (README, "antiswayd: the daemon"):
//  - RT loop: real-time settings, a 1 kHz PeriodicTimer on the absolute monotonic grid, one
//    RtCycle::tick per period; wake-up latency and tick compute time into histograms; overruns
//    counted (and, past rt.overrun_fault_count within rt.overrun_window_s, a fault).
//  - MPC: wakes on the same grid a little after each tick, and once per MPC period (counted in
//    loop ticks, so a late loop delays the MPC with it) solves from the newest snapshot and
//    publishes the plan. With Ipopt a solve slower than the deadline is discarded: the loop then
//    runs on the shifted previous plan.
//  - logging: drains the loop's event queue into spdlog.
// Page faults: the RT thread reads its own minor-fault count (getrusage RUSAGE_THREAD) once its
// loop has settled (after kSettleTicks ticks: memory locked, stack pre-faulted, every code path
// of a tick taken once), then at most once a second and at the end; the difference must stay 0.
// The caller owns every object the threads use, builds them (after commissioning), then calls
// start(); the main thread watches state() and asks for the end with request_quit().

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "common/rt/histogram.hpp"
#include "common/rt/latest_mailbox.hpp"
#include "common/rt/rt_thread.hpp"
#include "common/rt/seqlock.hpp"
#include "common/rt/spsc_queue.hpp"
#include "daemon/app/trace_ring.hpp"
#include "daemon/core/core_events.hpp"
#include "daemon/core/mpc_stage.hpp"
#include "daemon/core/rt_cycle.hpp"
#include "daemon/core/state_snapshot.hpp"
#include "daemon/core/supervisor.hpp"
#include "daemon/ctl/status.hpp"
#include "drivers/can/can_bus.hpp"

namespace antisway::app {

using EventQueue = rt::SpscQueue<core::CoreEvent, 4096>;
using SnapshotMailbox = rt::LatestMailbox<core::StateSnapshot>;
using PlanMailbox = rt::LatestMailbox<core::PlanMessage>;

// Runs on the RT thread after each tick, outside the compute-time measurement, with the tick's
// time: antiswayd-sim steps the simulated crane there, in lockstep with the daemon's SYNCs.
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void after_tick(std::int64_t now_ns, const core::RtCycle& cycle) noexcept = 0;
};

struct ThreadSettings {
  rt::RtSettings loop;                 // the RT loop thread (memory locking is process-wide)
  rt::RtSettings mpc;                  // the MPC thread
  std::int64_t period_ns = 1'000'000;  // PID period
  int mpc_period_ticks = 24;
  std::int64_t mpc_offset_ns = 300'000;  // MPC wake-ups this long after the loop's
  double mpc_deadline_s = 0.0;           // > 0: plans slower than this are discarded (Ipopt)
  int overrun_fault_count = 20;          // 0: overruns never fault
  double overrun_window_s = 1.0;
  std::size_t max_solve_times = 100'000;  // solve times kept for the metrics
};

// What the loop publishes for the other threads every few ticks.
struct LoopPublic {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  core::SupervisorState state = core::SupervisorState::kStartUp;
  const char* reason = "";  // string literal
  std::uint16_t statusword = 0;
  bool estimate_valid = false;
  drivers::BusCounters bus;
  drivers::BusState bus_state = drivers::BusState::kErrorActive;
  std::uint64_t shifted_plan_ticks = 0, expired_plan_ticks = 0, emcys = 0;
  std::uint64_t plans_taken = 0, late_plans_taken = 0;
  std::uint64_t stale_feedback_ticks = 0, old_feedback_ticks = 0, feedback_recounts = 0;
  std::uint64_t aged_slopes = 0, too_old_slopes = 0, max_slope_age_periods = 0;
  std::uint64_t estimator_resets = 0, estimator_retunes = 0;
  std::uint64_t late_ticks = 0, caught_up_periods = 0;  // RtCycleCounters'
};

struct MpcPublic {
  std::uint64_t solves = 0, failures = 0, discarded = 0;
  std::int64_t last_solve_ns = 0;
  std::int64_t max_solve_ns = 0;
  control::SolveStatus last_status = control::SolveStatus::kNotSolved;
};

class DaemonThreads {
 public:
  // Ticks after which the loop counts as settled for the page-fault count.
  static constexpr std::uint64_t kSettleTicks = 1000;
  // The first deadline comes this long after the set-up is done: the start-up lines are logged,
  // the control socket answers.
  static constexpr std::int64_t kStartMarginNs = 20'000'000;

  DaemonThreads(const ThreadSettings& settings, core::RtCycle& cycle, core::Supervisor& supervisor,
                control::StateEstimator& estimator, core::MpcStage& stage,
                SnapshotMailbox& snapshots, PlanMailbox& plans, EventQueue& events,
                drivers::CanBus& bus, TraceRing* trace, TickObserver* observer);
  ~DaemonThreads();
  DaemonThreads(const DaemonThreads&) = delete;
  DaemonThreads& operator=(const DaemonThreads&) = delete;

  // Starts the logger, the MPC thread and the RT loop; returns once both have applied their
  // real-time settings (memory locked, stacks pre-faulted) and the loop's first deadline is set,
  // kStartMarginNs (or two periods) after that. The warnings of that set-up are in rt_warning()
  // (empty when all worked); setup_ns() is how long it took.
  void start();
  // The RT loop ends at its next tick, then the MPC and logging threads (after a last drain).
  void request_quit() noexcept { quit_.store(true, std::memory_order_relaxed); }
  void join();

  // Any thread.
  core::SupervisorState state() const noexcept {
    return static_cast<core::SupervisorState>(state_.load(std::memory_order_acquire));
  }
  std::uint64_t ticks() const noexcept { return ticks_.load(std::memory_order_relaxed); }
  LoopPublic loop_public() const noexcept;
  MpcPublic mpc_public() const noexcept;
  rt::HistogramSnapshot wakeup_latency() const noexcept { return wakeup_.snapshot(); }
  rt::HistogramSnapshot tick_compute() const noexcept { return compute_.snapshot(); }
  // The RT thread's minor page faults since its loop settled (-1: not settled yet), as of its last
  // sample (at most a second old; exact after join()).
  std::int64_t rt_minor_faults_since_settle() const noexcept {
    return rt_faults_since_settle_.load(std::memory_order_relaxed);
  }
  // Those, the process's faults and its resident memory. Reads /proc: not for the RT thread.
  ctl::MemoryStatistics memory_statistics() const;
  const std::string& rt_warning() const { return rt_warning_; }
  bool realtime_scheduling() const { return realtime_; }
  std::int64_t origin_ns() const { return origin_ns_.load(std::memory_order_relaxed); }
  std::int64_t setup_ns() const { return setup_ns_; }
  // The largest wake-up latency of the loop's first second (of ticks), and how many of those
  // ticks were late by a period or more; exact once the first second has passed.
  std::int64_t first_second_max_latency_ns() const noexcept {
    return first_second_max_latency_ns_.load(std::memory_order_relaxed);
  }
  std::uint64_t first_second_overruns() const noexcept {
    return first_second_overruns_.load(std::memory_order_relaxed);
  }
  // The largest wake-up latency of the ticks after the first second (the same run without its
  // start: what the machine does under the daemon's load).
  std::int64_t later_max_latency_ns() const noexcept {
    return later_max_latency_ns_.load(std::memory_order_relaxed);
  }
  // After join(): the wall time of every MPC solve in microseconds (at most max_solve_times).
  const std::vector<double>& solve_times_us() const { return solve_times_us_; }

 private:
  void rt_loop();
  void mpc_loop();
  void log_loop();
  void drain_events();
  void wait_for_go() noexcept;

  ThreadSettings settings_;
  core::RtCycle& cycle_;
  core::Supervisor& supervisor_;
  control::StateEstimator& estimator_;
  core::MpcStage& stage_;
  SnapshotMailbox& snapshots_;
  PlanMailbox& plans_;
  EventQueue& events_;
  drivers::CanBus& bus_;
  TraceRing* trace_;
  TickObserver* observer_;

  std::thread rt_thread_, mpc_thread_, log_thread_;
  std::atomic<bool> quit_{false};
  std::atomic<bool> rt_done_{false};
  std::atomic<int> setups_done_{0};
  rt::RtSetupReport loop_report_, mpc_report_;
  std::string rt_warning_;
  bool realtime_ = false;
  std::atomic<bool> go_{false};             // set once origin_ns_ is
  std::atomic<std::int64_t> origin_ns_{0};  // the grid's first deadline
  std::int64_t setup_ns_ = 0;
  std::atomic<std::int64_t> first_second_max_latency_ns_{0};
  std::atomic<std::uint64_t> first_second_overruns_{0};
  std::atomic<std::int64_t> later_max_latency_ns_{0};

  std::atomic<std::uint8_t> state_{0};
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<std::int64_t> rt_faults_since_settle_{-1};
  rt::LatencyHistogram wakeup_, compute_;
  rt::Seqlock<LoopPublic> loop_public_;
  rt::Seqlock<MpcPublic> mpc_public_;
  std::vector<double> solve_times_us_;
};

}  // namespace antisway::app
