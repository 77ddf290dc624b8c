// RT setup (with a simulated refusing system and with the real one) and PeriodicTimer grid
// arithmetic with an injected clock.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <cerrno>
#include <cstdint>
#include <deque>
#include <stdexcept>
#include <thread>
#include <vector>

#include "common/rt/rt_thread.hpp"

namespace antisway::rt {
namespace {

// ---- setup -----------------------------------------------------------------------------------

int g_lock_error = 0, g_prefault_error = 0, g_fifo_error = 0, g_pin_error = 0, g_slack_error = 0;
std::vector<std::string> g_calls;

RtSystem fake_system() {
  return RtSystem{
      [] { return g_calls.push_back("lock"), g_lock_error; },
      [](std::size_t) { return g_calls.push_back("prefault"), g_prefault_error; },
      [](int) { return g_calls.push_back("fifo"), g_fifo_error; },
      [](int) { return g_calls.push_back("pin"), g_pin_error; },
      [](unsigned long) { return g_calls.push_back("slack"), g_slack_error; },
  };
}

void reset_fake(int lock, int prefault, int fifo, int pin, int slack) {
  g_lock_error = lock;
  g_prefault_error = prefault;
  g_fifo_error = fifo;
  g_pin_error = pin;
  g_slack_error = slack;
  g_calls.clear();
}

RtSettings all_steps() {
  RtSettings s;
  s.cpu = 1;
  return s;
}

TEST(RtSetup, RefusedSchedulingAndLockingBecomeWarningsNotFailures) {
  reset_fake(EPERM, 0, EPERM, 0, 0);
  const RtSetupReport r = apply_rt_settings(all_steps(), fake_system());
  EXPECT_FALSE(r.realtime_scheduling);
  EXPECT_FALSE(r.memory_locked);
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_EQ(r.warnings[0], "memory locking not permitted (EPERM): page faults may delay the loop");
  EXPECT_EQ(r.warnings[1], "real-time scheduling not permitted (EPERM): running best-effort");
  EXPECT_EQ(r.one_line(),
            "memory locking not permitted (EPERM): page faults may delay the loop; "
            "real-time scheduling not permitted (EPERM): running best-effort");
  ASSERT_EQ(r.steps.size(), 5u) << "the other steps are still applied";
  EXPECT_EQ(r.steps[4].message(), "SCHED_FIFO priority 80: EPERM (Operation not permitted)");
  EXPECT_EQ(r.steps[2].message(), "timer slack 1 ns: ok");
}

TEST(RtSetup, StepsRunInOrderMemoryFirstSchedulingLast) {
  reset_fake(0, 0, 0, 0, 0);
  const RtSetupReport r = apply_rt_settings(all_steps(), fake_system());
  EXPECT_EQ(g_calls, (std::vector<std::string>{"lock", "prefault", "slack", "pin", "fifo"}));
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(r.one_line(), "");
  EXPECT_TRUE(r.realtime_scheduling);
  EXPECT_TRUE(r.memory_locked);
}

TEST(RtSetup, EveryKindOfFailureGetsItsOwnSentence) {
  reset_fake(ENOMEM, ERANGE, EINVAL, EINVAL, EPERM);
  const RtSetupReport r = apply_rt_settings(all_steps(), fake_system());
  ASSERT_EQ(r.warnings.size(), 5u);
  EXPECT_EQ(r.warnings[0],
            "memory locking failed (ENOMEM: locked-memory limit too low, raise LimitMEMLOCK): "
            "page faults may delay the loop");
  EXPECT_EQ(r.warnings[1],
            "stack pre-fault of 256 KiB skipped (larger than the thread's stack): first deep "
            "calls may page-fault");
  EXPECT_EQ(r.warnings[2],
            "timer slack of 1 ns not permitted (EPERM): wake-ups may be up to 50 us late");
  EXPECT_EQ(r.warnings[3],
            "pinning to CPU 1 failed (EINVAL (Invalid argument)): running on any CPU");
  EXPECT_EQ(r.warnings[4],
            "real-time scheduling failed (EINVAL (Invalid argument)): running best-effort");
}

TEST(RtSetup, DisabledStepsAreNotAttempted) {
  reset_fake(EPERM, EPERM, EPERM, EPERM, EPERM);
  RtSettings s;
  s.lock_memory = false;
  s.prefault_stack_kib = 0;
  s.fifo_priority = 0;
  s.cpu = -1;
  s.timer_slack_ns = 0;
  const RtSetupReport r = apply_rt_settings(s, fake_system());
  EXPECT_TRUE(g_calls.empty());
  EXPECT_TRUE(r.steps.empty());
  EXPECT_TRUE(r.warnings.empty());
}

TEST(RtSetup, SingleStepsRejectImpossibleArguments) {
  EXPECT_EQ(set_fifo_priority(0).error, EINVAL);
  EXPECT_EQ(set_fifo_priority(100).error, EINVAL);
  EXPECT_EQ(pin_to_cpu(-1).error, EINVAL);
  EXPECT_EQ(pin_to_cpu(CPU_SETSIZE).error, EINVAL);
  EXPECT_EQ(prefault_stack(std::size_t{1} << 30).error, ERANGE) << "1 TiB is more than any stack";
  EXPECT_TRUE(prefault_stack(0).ok());
  EXPECT_EQ(errno_text(EPERM), "EPERM (Operation not permitted)");
}

// On the real system each step either takes effect (checked through the OS) or yields a
// warning; nothing throws. Runs on its own thread so the test runner's thread keeps its policy.
// mlockall is left out: under sanitizers it would try to lock their huge shadow mappings.
TEST(RtSetup, RealSystemEitherAppliesEachStepOrWarns) {
  std::thread worker([] {
    const int cpu = sched_getcpu();
    ASSERT_GE(cpu, 0);
    RtSettings s;
    s.lock_memory = false;
    s.prefault_stack_kib = 64;
    s.fifo_priority = 5;
    s.cpu = cpu;
    s.timer_slack_ns = 1;
    const RtSetupReport r = apply_rt_settings(s);
    ASSERT_EQ(r.steps.size(), 4u);
    std::size_t failed = 0;
    for (const RtStepResult& step : r.steps) failed += step.ok() ? 0 : 1;
    EXPECT_EQ(r.warnings.size(), failed);

    EXPECT_TRUE(r.steps[0].ok()) << "64 KiB fit on a default thread stack: "
                                 << r.steps[0].message();
    if (r.steps[1].ok()) {
      // Linux >= 6.7 gives SCHED_FIFO threads zero slack, overriding the 1 ns set before.
      const int slack_ns = prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
      if (r.realtime_scheduling) {
        EXPECT_LE(slack_ns, 1);
      } else {
        EXPECT_EQ(slack_ns, 1);
      }
    }
    if (r.steps[2].ok()) {
      cpu_set_t set;
      ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof set, &set), 0);
      EXPECT_EQ(CPU_COUNT(&set), 1);
      EXPECT_TRUE(CPU_ISSET(cpu, &set));
    }
    int policy = -1;
    sched_param param{};
    ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy, &param), 0);
    if (r.realtime_scheduling) {
      EXPECT_EQ(policy, SCHED_FIFO);
      EXPECT_EQ(param.sched_priority, 5);
    } else {
      EXPECT_NE(policy, SCHED_FIFO);
      EXPECT_NE(r.one_line().find("real-time scheduling"), std::string::npos);
    }
  });
  worker.join();
}

// ---- PeriodicTimer -----------------------------------------------------------------------------

// Time moves only when the test says so: a sleep ends at its deadline (or at once if it has
// passed) plus the next scripted wake-up delay.
class FakeClock final : public TickClock {
 public:
  std::int64_t now = 0;
  std::deque<std::int64_t> wake_delays_ns;
  std::vector<std::int64_t> sleeps;

  std::int64_t now_ns() noexcept override { return now; }
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override {
    sleeps.push_back(deadline_ns);
    if (deadline_ns > now) now = deadline_ns;
    if (!wake_delays_ns.empty()) {
      now += wake_delays_ns.front();
      wake_delays_ns.pop_front();
    }
  }
};

TEST(PeriodicTimer, DeadlinesStayOnTheGridWhateverTheLatency) {
  FakeClock clock;
  PeriodicTimer timer(1'000'000, clock);
  timer.start_at(5'000'000);
  clock.wake_delays_ns = {10'000, 250'000, 0, 999'999};
  const std::int64_t expected_latency[] = {10'000, 250'000, 0, 999'999};
  for (int k = 0; k < 4; ++k) {
    const Tick t = timer.wait();
    EXPECT_EQ(t.index, static_cast<std::uint64_t>(k));
    EXPECT_EQ(t.deadline_ns, 5'000'000 + k * 1'000'000);
    EXPECT_EQ(t.latency_ns, expected_latency[k]);
    EXPECT_EQ(t.woke_ns, t.deadline_ns + expected_latency[k]);
    EXPECT_FALSE(t.overrun()) << "late by less than a period";
    clock.now += 100'000;  // the tick's work
  }
  EXPECT_EQ(clock.sleeps, (std::vector<std::int64_t>{5'000'000, 6'000'000, 7'000'000, 8'000'000}));
  EXPECT_EQ(timer.ticks(), 4u);
  EXPECT_EQ(timer.overruns(), 0u);
  EXPECT_EQ(timer.next_deadline_ns(), 9'000'000);
}

TEST(PeriodicTimer, StartPutsTheFirstDeadlineOnePeriodFromNow) {
  FakeClock clock;
  clock.now = 123;
  PeriodicTimer timer(1'000, clock);
  timer.start();
  EXPECT_EQ(timer.next_deadline_ns(), 1'123);
  PeriodicTimer lazy(1'000, clock);
  EXPECT_EQ(lazy.wait().deadline_ns, 1'123) << "wait() starts an unstarted timer";
}

TEST(PeriodicTimer, SkipMissedReanchorsOnTheLatestPassedGridPoint) {
  FakeClock clock;
  PeriodicTimer timer(1'000, clock, OverrunPolicy::kSkipMissed);
  timer.start_at(1'000);
  EXPECT_EQ(timer.wait().latency_ns, 0);
  clock.now += 3'500;  // work until 4500: the deadlines 2000, 3000 and 4000 pass

  const Tick late = timer.wait();
  EXPECT_EQ(late.deadline_ns, 2'000);
  EXPECT_EQ(late.woke_ns, 4'500);
  EXPECT_EQ(late.latency_ns, 2'500);
  EXPECT_EQ(late.missed_periods, 2u);
  EXPECT_TRUE(late.overrun());
  // Re-anchored on 4000 (index 3): the next tick is 5000, index 4.
  const Tick next = timer.wait();
  EXPECT_EQ(next.deadline_ns, 5'000);
  EXPECT_EQ(next.index, 4u);
  EXPECT_EQ(next.latency_ns, 0);
  EXPECT_EQ(timer.overruns(), 1u);
  EXPECT_EQ(timer.skipped_periods(), 2u);
  EXPECT_EQ(timer.ticks(), 3u);
}

TEST(PeriodicTimer, RunLateKeepsEveryPeriodAndCatchesUpBackToBack) {
  FakeClock clock;
  PeriodicTimer timer(1'000, clock, OverrunPolicy::kRunLate);
  timer.start_at(1'000);
  timer.wait();
  clock.now += 3'500;  // until 4500
  const Tick t1 = timer.wait();
  EXPECT_EQ(t1.deadline_ns, 2'000);
  EXPECT_EQ(t1.missed_periods, 2u);
  const Tick t2 = timer.wait();
  EXPECT_EQ(t2.deadline_ns, 3'000);
  EXPECT_EQ(t2.index, 2u);
  EXPECT_EQ(t2.latency_ns, 1'500);
  EXPECT_EQ(t2.missed_periods, 1u);
  const Tick t3 = timer.wait();
  EXPECT_EQ(t3.deadline_ns, 4'000);
  EXPECT_EQ(t3.latency_ns, 500);
  EXPECT_FALSE(t3.overrun());
  const Tick t4 = timer.wait();
  EXPECT_EQ(t4.deadline_ns, 5'000);
  EXPECT_EQ(t4.latency_ns, 0);
  EXPECT_EQ(timer.overruns(), 2u);
  EXPECT_EQ(timer.skipped_periods(), 0u);
}

TEST(PeriodicTimer, AnOverrunStartsAtExactlyOnePeriodLate) {
  FakeClock clock;
  PeriodicTimer timer(1'000, clock);
  timer.start_at(1'000);
  clock.wake_delays_ns = {999, 1'000};
  EXPECT_FALSE(timer.wait().overrun());  // woke at 1999, before the next deadline 2000
  const Tick t = timer.wait();           // deadline 2000, woke at 3000 = the next deadline
  EXPECT_TRUE(t.overrun());
  EXPECT_EQ(t.missed_periods, 1u);
  EXPECT_EQ(timer.next_deadline_ns(), 4'000);
}

TEST(PeriodicTimer, RejectsANonPositivePeriod) {
  FakeClock clock;
  EXPECT_THROW(PeriodicTimer(0, clock), std::invalid_argument);
  EXPECT_THROW(PeriodicTimer(-1'000, clock), std::invalid_argument);
}

// The real clock: clock_nanosleep(TIMER_ABSTIME) never returns before the deadline (a guarantee
// of the call, not a timing assertion).
TEST(PeriodicTimer, MonotonicClockNeverWakesBeforeTheDeadline) {
  PeriodicTimer timer(200'000, monotonic_tick_clock());
  for (int k = 0; k < 5; ++k) {
    const Tick t = timer.wait();
    EXPECT_GE(t.latency_ns, 0);
    EXPECT_GE(t.woke_ns, t.deadline_ns);
  }
  EXPECT_EQ(timer.ticks(), 5u);
}

}  // namespace
}  // namespace antisway::rt
