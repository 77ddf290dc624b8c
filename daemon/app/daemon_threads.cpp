#include "daemon/app/daemon_threads.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <vector>

#include "common/rt/process_memory.hpp"
#include "control/payload_velocity.hpp"
#include "daemon/app/event_log.hpp"
#include "daemon/core/overrun_watch.hpp"

namespace antisway::app {

namespace {

constexpr int kPublishEveryTicks = 10;
// The fault count is sampled once a second, on a tick between two publications (a getrusage call
// is a system call of about a microsecond: never on a tick that already does more).
constexpr std::uint64_t kFaultSampleEveryTicks = 1000;
constexpr std::uint64_t kFaultSamplePhase = kPublishEveryTicks / 2;

}  // namespace

DaemonThreads::DaemonThreads(const ThreadSettings& settings, core::RtCycle& cycle,
                             core::Supervisor& supervisor, control::StateEstimator& estimator,
                             core::MpcStage& stage, SnapshotMailbox& snapshots, PlanMailbox& plans,
                             EventQueue& events, drivers::CanBus& bus, TraceRing* trace,
                             TickObserver* observer)
    : settings_(settings),
      cycle_(cycle),
      supervisor_(supervisor),
      estimator_(estimator),
      stage_(stage),
      snapshots_(snapshots),
      plans_(plans),
      events_(events),
      bus_(bus),
      trace_(trace),
      observer_(observer) {
  solve_times_us_.reserve(settings_.max_solve_times);
  state_.store(static_cast<std::uint8_t>(supervisor_.state()), std::memory_order_relaxed);
}

DaemonThreads::~DaemonThreads() {
  request_quit();
  join();
}

void DaemonThreads::start() {
  const std::int64_t setup_from_ns = rt::monotonic_tick_clock().now_ns();
  log_thread_ = std::thread([this] { log_loop(); });
  mpc_thread_ = std::thread([this] { mpc_loop(); });
  rt_thread_ = std::thread([this] { rt_loop(); });
  // The grid's origin is taken only once both threads are set up: memory locking faults in every
  // mapped page of the process (in the test VM, over 9p, that took 0.6 s) and must not eat into
  // the first periods, nor may the devices' heartbeat consumers, armed by the loop's first master
  // heartbeat, see a gap right after it.
  while (setups_done_.load(std::memory_order_acquire) < 2) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const std::int64_t now_ns = rt::monotonic_tick_clock().now_ns();
  setup_ns_ = now_ns - setup_from_ns;
  origin_ns_.store(now_ns + std::max<std::int64_t>(kStartMarginNs, 2 * settings_.period_ns),
                   std::memory_order_relaxed);
  go_.store(true, std::memory_order_release);
  go_.notify_all();
  realtime_ = loop_report_.realtime_scheduling;
  // One line for both threads: the loop's warnings, and the MPC thread's where they differ.
  std::string w = loop_report_.one_line();
  for (const std::string& m : mpc_report_.warnings) {
    if (std::find(loop_report_.warnings.begin(), loop_report_.warnings.end(), m) ==
        loop_report_.warnings.end()) {
      w += (w.empty() ? "MPC thread: " : "; MPC thread: ") + m;
    }
  }
  rt_warning_ = w;
}

void DaemonThreads::wait_for_go() noexcept {
  while (!go_.load(std::memory_order_acquire)) go_.wait(false, std::memory_order_acquire);
}

void DaemonThreads::join() {
  if (rt_thread_.joinable()) rt_thread_.join();
  if (mpc_thread_.joinable()) mpc_thread_.join();
  if (log_thread_.joinable()) log_thread_.join();
}

LoopPublic DaemonThreads::loop_public() const noexcept { return loop_public_.read(); }

MpcPublic DaemonThreads::mpc_public() const noexcept { return mpc_public_.read(); }

ctl::MemoryStatistics DaemonThreads::memory_statistics() const {
  ctl::MemoryStatistics m;
  m.rt_thread_minor_faults_since_settle = rt_minor_faults_since_settle();
  const rt::PageFaults process = rt::process_page_faults();
  m.process_minor_faults = static_cast<std::uint64_t>(process.minor);
  m.process_major_faults = static_cast<std::uint64_t>(process.major);
  const rt::ResidentMemory resident = rt::resident_memory();
  m.rss_bytes = resident.rss_bytes;
  m.locked_bytes = resident.locked_bytes;
  return m;
}

void DaemonThreads::rt_loop() {
  loop_report_ = rt::apply_rt_settings(settings_.loop);
  setups_done_.fetch_add(1, std::memory_order_release);
  wait_for_go();
  const std::int64_t origin_ns = origin_ns_.load(std::memory_order_relaxed);

  rt::TickClock& clock = rt::monotonic_tick_clock();
  rt::PeriodicTimer timer(settings_.period_ns, clock, rt::OverrunPolicy::kSkipMissed);
  timer.start_at(origin_ns);
  core::OverrunWatch overrun_watch(settings_.overrun_fault_count, settings_.overrun_window_s);
  std::uint64_t overruns = 0;
  const double period_s = static_cast<double>(settings_.period_ns) * 1e-9;
  std::uint64_t loop_ticks = 0;  // wait() calls since this loop started
  const auto first_second_ticks =
      static_cast<std::uint64_t>(std::max<std::int64_t>(1, 1'000'000'000 / settings_.period_ns));
  std::int64_t first_second_max_ns = 0;
  core::SupervisorState published_state = supervisor_.state();
  const char* published_reason = supervisor_.last_reason();
  std::uint64_t first_second_overruns = 0;
  std::int64_t later_max_ns = 0;
  std::int64_t settled_minor_faults = -1;

  while (!quit_.load(std::memory_order_relaxed)) {
    const rt::Tick t = timer.wait();
    wakeup_.record(t.latency_ns);
    if (loop_ticks < first_second_ticks) {
      first_second_max_ns = std::max(first_second_max_ns, t.latency_ns);
      if (t.overrun()) ++first_second_overruns;
      first_second_max_latency_ns_.store(first_second_max_ns, std::memory_order_relaxed);
      first_second_overruns_.store(first_second_overruns, std::memory_order_relaxed);
    } else if (t.latency_ns > later_max_ns) {
      later_max_ns = t.latency_ns;
      later_max_latency_ns_.store(later_max_ns, std::memory_order_relaxed);
    }
    if (t.overrun()) {
      cycle_.note_overrun(t.woke_ns, t.missed_periods, t.latency_ns);
      if (overrun_watch.note(t.woke_ns)) {
        supervisor_.fault_after_stop(t.woke_ns, "too many loop overruns");
      }
      ++overruns;
    }
    cycle_.tick(t.woke_ns);
    const std::int64_t done_ns = clock.now_ns();
    compute_.record(done_ns - t.woke_ns);
    // The tick's own time, not when it finished: a simulated crane counts the SYNC's period on
    // the timer's grid as the loop did (RtCycle's late-tick catch-up).
    if (observer_) observer_->after_tick(t.woke_ns, cycle_);

    const core::RtCycleOutput& out = cycle_.output();
    if (trace_) {
      const control::State& x = out.state_used;
      ctl::TraceRow row;
      // Loop time: the loop's period count (a late tick's skipped periods count), which a
      // simulated crane's time in lockstep with catch-up follows too.
      row.t_s = static_cast<double>(cycle_.output().tick) * period_s;
      row.w_mps = out.reference_mps;
      // The rope the loop used: the hoist's when there is one, else the model's.
      row.payload_vel_mps = control::payload_velocity_mps(x[1], out.rope_length_m, x[2], x[3]);
      row.cart_pos_m = x[0];
      row.cart_vel_mps = x[1];
      row.theta_rad = x[2];
      row.theta_dot_radps = x[3];
      row.force_N = out.force_n;
      row.force_ff_N = out.force_ff_n;
      row.disturbance_N = estimator_.force_disturbance_n();
      trace_->push(row);
    }
    const std::uint64_t ticks = cycle_.counters().ticks;
    state_.store(static_cast<std::uint8_t>(supervisor_.state()), std::memory_order_release);
    ticks_.store(ticks, std::memory_order_relaxed);
    // At once when the state or its reason changed (the status must never pair a new state with
    // the previous reason), else every few ticks.
    if (ticks % kPublishEveryTicks == 0 || supervisor_.state() != published_state ||
        supervisor_.last_reason() != published_reason) {
      published_state = supervisor_.state();
      published_reason = supervisor_.last_reason();
      LoopPublic p;
      p.ticks = ticks;
      p.overruns = overruns;
      p.state = supervisor_.state();
      p.reason = supervisor_.last_reason();
      p.statusword = cycle_.drive().feedback().statusword;
      p.estimate_valid = cycle_.estimate_started();
      p.bus = bus_.counters();
      p.bus_state = bus_.state();
      const core::RtCycleCounters& c = cycle_.counters();
      p.shifted_plan_ticks = c.shifted_plan_ticks;
      p.expired_plan_ticks = c.expired_plan_ticks;
      p.emcys = c.emcys;
      p.plans_taken = c.plans_taken;
      p.late_plans_taken = c.late_plans_taken;
      p.stale_feedback_ticks = c.stale_feedback_ticks;
      p.old_feedback_ticks = c.old_feedback_ticks;
      p.feedback_recounts = c.feedback_recounts;
      p.aged_slopes = c.aged_slopes;
      p.too_old_slopes = c.too_old_slopes;
      p.max_slope_age_periods = c.max_slope_age_periods;
      p.estimator_resets = c.estimator_resets;
      p.estimator_retunes = c.estimator_retunes;
      p.late_ticks = c.late_ticks;
      p.caught_up_periods = c.caught_up_periods;
      loop_public_.write(p);
    }
    ++loop_ticks;
    if (loop_ticks == kSettleTicks) {
      settled_minor_faults = rt::thread_page_faults().minor;
      rt_faults_since_settle_.store(0, std::memory_order_relaxed);
    } else if (settled_minor_faults >= 0 && ticks % kFaultSampleEveryTicks == kFaultSamplePhase) {
      rt_faults_since_settle_.store(rt::thread_page_faults().minor - settled_minor_faults,
                                    std::memory_order_relaxed);
    }
  }
  if (settled_minor_faults >= 0) {
    rt_faults_since_settle_.store(rt::thread_page_faults().minor - settled_minor_faults,
                                  std::memory_order_relaxed);
  }
  // A last publication, so the main thread sees the final counters.
  LoopPublic p = loop_public_.read();
  p.ticks = cycle_.counters().ticks;
  p.overruns = overruns;
  p.state = supervisor_.state();
  p.reason = supervisor_.last_reason();
  p.statusword = cycle_.drive().feedback().statusword;
  p.plans_taken = cycle_.counters().plans_taken;
  p.late_plans_taken = cycle_.counters().late_plans_taken;
  p.stale_feedback_ticks = cycle_.counters().stale_feedback_ticks;
  p.old_feedback_ticks = cycle_.counters().old_feedback_ticks;
  p.feedback_recounts = cycle_.counters().feedback_recounts;
  p.aged_slopes = cycle_.counters().aged_slopes;
  p.too_old_slopes = cycle_.counters().too_old_slopes;
  p.max_slope_age_periods = cycle_.counters().max_slope_age_periods;
  p.estimator_resets = cycle_.counters().estimator_resets;
  p.estimator_retunes = cycle_.counters().estimator_retunes;
  p.late_ticks = cycle_.counters().late_ticks;
  p.caught_up_periods = cycle_.counters().caught_up_periods;
  loop_public_.write(p);
  rt_done_.store(true, std::memory_order_release);
}

void DaemonThreads::mpc_loop() {
  mpc_report_ = rt::apply_rt_settings(settings_.mpc);
  setups_done_.fetch_add(1, std::memory_order_release);
  wait_for_go();

  rt::TickClock& clock = rt::monotonic_tick_clock();
  rt::PeriodicTimer timer(settings_.period_ns, clock, rt::OverrunPolicy::kSkipMissed);
  timer.start_at(origin_ns_.load(std::memory_order_relaxed) + settings_.mpc_offset_ns);
  const auto period = static_cast<std::uint64_t>(std::max(1, settings_.mpc_period_ticks));
  bool solved_once = false;
  std::uint64_t next_due_tick = 0;
  MpcPublic pub;
  std::uint64_t discarded_logged = 0;

  while (!rt_done_.load(std::memory_order_acquire)) {
    timer.wait();
    core::StateSnapshot s;
    if (!snapshots_.read(s)) continue;
    if (!s.estimate_valid) continue;
    // Nothing to plan once the drive is off for good.
    if (s.supervisor == core::SupervisorState::kFault ||
        s.supervisor == core::SupervisorState::kStopped) {
      continue;
    }
    if (solved_once && s.tick < next_due_tick) continue;
    const std::int64_t t0 = clock.now_ns();
    core::PlanMessage m = stage_.run(s);
    const std::int64_t solve_ns = clock.now_ns() - t0;
    m.solve_time_s = static_cast<double>(solve_ns) * 1e-9;
    solved_once = true;
    next_due_tick = (s.tick / period + 1) * period;
    if (solve_times_us_.size() < solve_times_us_.capacity()) {
      solve_times_us_.push_back(static_cast<double>(solve_ns) * 1e-3);
    }
    pub.solves = stage_.solves();
    pub.failures = stage_.failures();
    pub.last_solve_ns = solve_ns;
    pub.max_solve_ns = std::max(pub.max_solve_ns, solve_ns);
    pub.last_status = m.status;
    if (settings_.mpc_deadline_s > 0.0 && m.solve_time_s > settings_.mpc_deadline_s) {
      // Too late to be the plan of this period: the loop keeps the shifted previous plan.
      ++pub.discarded;
      if (pub.discarded == 1 || pub.discarded - discarded_logged >= 100) {
        spdlog::warn("MPC solve took {:.1f} ms (deadline {:.1f} ms): plan discarded ({} so far)",
                     m.solve_time_s * 1e3, settings_.mpc_deadline_s * 1e3, pub.discarded);
        discarded_logged = pub.discarded;
      }
    } else {
      plans_.write(m);
    }
    mpc_public_.write(pub);
    stage_.after_plan();
  }
}

void DaemonThreads::drain_events() {
  events_.drain([this](const core::CoreEvent& e) {
    log_event_line(describe_event(e, origin_ns_.load(std::memory_order_relaxed)));
  });
}

void DaemonThreads::log_loop() {
  wait_for_go();  // nothing to log before the loop runs; the origin is known from then on
  std::uint64_t dropped_reported = 0;
  for (;;) {
    const bool last = rt_done_.load(std::memory_order_acquire);
    drain_events();
    const std::uint64_t dropped = events_.dropped();
    if (dropped != dropped_reported) {
      spdlog::warn("{} loop events were dropped (queue full)", dropped - dropped_reported);
      dropped_reported = dropped;
    }
    if (last) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace antisway::app
