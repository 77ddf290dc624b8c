// The daemon's logic against crane-sim in lockstep (in-process bus) when the drive's answers to
// a SYNC do not all reach the loop before its next tick, as on a loaded machine where crane-sim
// runs late: some ticks read them a tick late, and the tick after a late one may read only the
// older SYNC's pair. Independent truth: the same run with every answer on time (test_daemon_
// lockstep's tolerances, its quantisation and noise being the same in both), and the count of
// SYNCs, which a lost frame must not leave the loop blind on.
//
// Found in the loaded test VM (stress-ng beside it): with 3.5 % of the ticks late, the paper
// run at 10 ms overshot 8.2 % instead of 2.7 %, its RMS speed error doubled and a cruise ran at
// 1.42 m/s with 6.7 deg of sway. Reproduced here before the fix: 10 % late ticks made the
// overshoot 27 % and the RMS speed error 0.12 m/s (the PID kicked by full force both ways).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "daemon/core/daemon_assembly.hpp"
#include "tests/common/near.hpp"
#include "tests/common/paper_at_cycle.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/scenario/metrics.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

crane_sim::LockstepOptions paper_at(double cycle_s) {
  const double base_s = scenario::paper_scenario().controller.scheme.pid.period_s;
  const scenario::ScenarioFile f = test::paper_scenario_at_cycle(cycle_s);
  crane_sim::LockstepOptions o;
  o.controller = f.controller;
  o.scheme = control::SchemeKind::kMpcPid;
  o.sim.period_s = cycle_s;
  o.sim.sensors = sim::at_sample_period(o.sim.sensors, base_s, cycle_s);
  o.can.sync_period_s = cycle_s;
  return o;
}

scenario::Metrics metrics_of(const crane_sim::LockstepOptions& o,
                             const crane_sim::LockstepResult& r) {
  return scenario::compute_metrics(
      r.trace, scenario::metric_windows(o.sim, o.controller.reference_speed_mps, 15.0), {});
}

void print(const char* run, const scenario::Metrics& m, const core::RtCycleCounters& c) {
  std::printf(
      "%-9s max|th| %.3f deg  resid %.3f deg  overshoot %.2f %%  rms %.4f m/s  dist peak %.4f "
      "m/s  stop %.3f m | predicted-only ticks %llu (with unusable answers %llu), recounts %llu\n",
      run, m.max_abs_theta_deg, m.residual_sway_deg, m.overshoot_pct, m.rms_vel_error_mps,
      m.disturbance_peak_dev_mps, m.stop_distance_m,
      static_cast<unsigned long long>(c.stale_feedback_ticks),
      static_cast<unsigned long long>(c.old_feedback_ticks),
      static_cast<unsigned long long>(c.feedback_recounts));
}

// What a kick of the PID moves (the bug made the overshoot 27 % for 2.4 % and the RMS speed
// error 0.12 m/s for 0.012) with test_daemon_lockstep's tolerances. The sway gets twice those:
// a tick that predicts only gives the filter one angle less, which moves the small residual
// swings by a tenth of a degree at 10 ms (0.63 for 0.74 deg measured) without a kick.
void expect_as_on_time(const scenario::Metrics& b, const scenario::Metrics& a) {
  using test::near;
  EXPECT_PRED4(near, b.max_abs_theta_deg, a.max_abs_theta_deg, 0.1, 0.20);
  EXPECT_PRED4(near, b.residual_sway_deg, a.residual_sway_deg, 0.1, 0.20);
  EXPECT_PRED4(near, b.overshoot_pct, a.overshoot_pct, 0.5, 0.10);
  EXPECT_PRED4(near, b.rms_vel_error_mps, a.rms_vel_error_mps, 0.005, 0.10);
  EXPECT_PRED4(near, b.disturbance_peak_dev_mps, a.disturbance_peak_dev_mps, 0.005, 0.10);
  EXPECT_PRED4(near, b.stop_distance_m, a.stop_distance_m, 0.03, 0.05);
}

class LateDriveAnswers : public ::testing::TestWithParam<int> {};

// A tenth of the ticks (drawn with a fixed seed) read none of the previous SYNC's answers; the
// next tick reads them with its own, or, when it is late too, only them.
TEST_P(LateDriveAnswers, OneTickLateLeaveThePaperRunAsWithAnswersOnTime) {
  const double cycle_s = GetParam() * 1e-3;
  const crane_sim::LockstepOptions on_time = paper_at(cycle_s);
  const crane_sim::LockstepResult a = crane_sim::run_lockstep(on_time);
  ASSERT_TRUE(a.commissioned);
  EXPECT_EQ(a.counters.stale_feedback_ticks, 0u);

  crane_sim::LockstepOptions late = on_time;
  std::mt19937 rng(20261220u + static_cast<unsigned>(GetParam()));
  std::bernoulli_distribution tenth(0.1);
  std::uint64_t late_ticks = 0, late_twice = 0;
  bool previous_late = false;
  late.answers_in_time = [&](std::uint64_t) {
    const bool now_late = tenth(rng);
    late_ticks += now_late;
    late_twice += now_late && previous_late;
    previous_late = now_late;
    return now_late ? 0 : -1;
  };
  const crane_sim::LockstepResult b = crane_sim::run_lockstep(late);
  ASSERT_TRUE(b.commissioned);
  const scenario::Metrics ma = metrics_of(on_time, a), mb = metrics_of(late, b);
  print("on time", ma, a.counters);
  print("late", mb, b.counters);
  std::printf("late ticks %llu, of them right after a late one %llu\n",
              static_cast<unsigned long long>(late_ticks),
              static_cast<unsigned long long>(late_twice));

  // The case that kicked happened (a tick read only the older SYNC's pair), each late tick
  // predicted only, and nothing was taken for a lost frame.
  ASSERT_GT(late_twice, 0u);
  EXPECT_GE(b.counters.stale_feedback_ticks, late_ticks);
  EXPECT_GT(b.counters.old_feedback_ticks, 0u);
  EXPECT_EQ(b.counters.feedback_recounts, 0u);
  EXPECT_EQ(b.counters.nonfinite_caught, 0u);
  expect_as_on_time(mb, ma);
}

INSTANTIATE_TEST_SUITE_P(Cycles, LateDriveAnswers, ::testing::Values(1, 10),
                         [](const auto& info) { return std::to_string(info.param) + "ms"; });

// One TPDO2 (COB-ID 0x281: drive node 1) lost in the cruise. Every later pair comes in time but
// the count stays one SYNC behind: after feedback_forgive_ticks ticks of that (50 ms, as
// make_rt_cycle_config sets it) the loop counts from the present again, and the run is as
// without the loss.
TEST(LateDriveAnswers, ALostTpdoIsRecountedAfterFiftyMilliseconds) {
  const double cycle_s = 0.001;
  const crane_sim::LockstepOptions on_time = paper_at(cycle_s);
  const crane_sim::LockstepResult a = crane_sim::run_lockstep(on_time);
  crane_sim::LockstepOptions lossy = on_time;
  bool lost = false;
  const auto loss_tick = static_cast<std::uint64_t>(std::lround(4.0 / cycle_s));
  lossy.lose_answer = [&](const drivers::CanFrame& f, std::uint64_t tick) {
    if (lost || tick < loss_tick || f.id != 0x281) return false;
    lost = true;
    return true;
  };
  const crane_sim::LockstepResult b = crane_sim::run_lockstep(lossy);
  ASSERT_TRUE(b.commissioned);
  ASSERT_TRUE(lost);
  print("on time", metrics_of(on_time, a), a.counters);
  print("one lost", metrics_of(lossy, b), b.counters);
  EXPECT_EQ(b.counters.feedback_recounts, 1u);
  // The tick with the TPDO1 alone, then 49 ticks of pairs one SYNC behind, all with answers
  // that could not be used; the 50th is current.
  EXPECT_EQ(b.counters.stale_feedback_ticks, 50u);
  EXPECT_EQ(b.counters.old_feedback_ticks, 50u);
  expect_as_on_time(metrics_of(lossy, b), metrics_of(on_time, a));
}

}  // namespace
}  // namespace antisway
