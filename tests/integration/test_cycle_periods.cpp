// Every control cycle the configuration accepts really works: the paper's scenario with the
// daemon's control logic against crane-sim's CANopen nodes in lockstep (in-process bus) at a
// PID = SYNC period of 1, 2, 5 and 10 ms, against the offline runner at the same periods.
// Independent truth: the offline runner never touches the bus or crane-sim; crane-sim's physics
// period comes from the drive's 0x1006, which the daemon's commissioning writes, so a plant that
// stepped 1 ms per SYNC (the bug this guards against) would run 2-10x slow and miss every bound.
// The moved configuration keeps what is physical (daemon/config/cycle_period.hpp): the MPC period
// becomes 24, 24, 25, 30 ms, the inclinometer delay stays 10 ms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "daemon/config/cycle_period.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "tests/common/near.hpp"
#include "tests/common/paper_at_cycle.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/scenario/metrics.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

struct Runs {
  scenario::Metrics offline, lockstep;
  std::size_t trace_rows = 0;
  double last_row_t_s = 0.0;
  std::uint64_t shifted_plan_ticks = 0, expired_plan_ticks = 0, mpc_failures = 0;
  double mpc_period_s = 0.0;  // the moved configuration's
};

// The daemon logic against crane-sim in lockstep with `controller` (already at the cycle),
// crane-sim's sensors resampled from `base_s` and the SYNC at the cycle.
crane_sim::LockstepOptions lockstep_at(const config::ControllerConfig& controller, double base_s,
                                       double cycle_s) {
  crane_sim::LockstepOptions o;
  o.controller = controller;
  o.scheme = control::SchemeKind::kMpcPid;
  o.sim.period_s = cycle_s;  // as crane-sim's scenario would say; 0x1006 decides
  o.sim.sensors = sim::at_sample_period(o.sim.sensors, base_s, cycle_s);
  o.can.sync_period_s = cycle_s;
  return o;
}

Runs run_at(double cycle_s) {
  const double base_s = scenario::paper_scenario().controller.scheme.pid.period_s;
  const scenario::ScenarioFile f = test::paper_scenario_at_cycle(cycle_s);
  Runs r;
  r.offline = scenario::run_scenario(f, {control::SchemeKind::kMpcPid, true}).metrics;

  r.mpc_period_s = f.controller.scheme.mpc.period_s;
  const crane_sim::LockstepOptions o = lockstep_at(f.controller, base_s, cycle_s);
  const crane_sim::LockstepResult l = crane_sim::run_lockstep(o);
  EXPECT_TRUE(l.commissioned);
  r.trace_rows = l.trace.size();
  r.last_row_t_s = l.trace.empty() ? 0.0 : l.trace.back().t_s;
  r.shifted_plan_ticks = l.counters.shifted_plan_ticks;
  r.expired_plan_ticks = l.counters.expired_plan_ticks;
  r.mpc_failures = l.mpc_failures;
  r.lockstep = scenario::compute_metrics(
      l.trace, scenario::metric_windows(o.sim, o.controller.reference_speed_mps, 15.0), {});
  return r;
}

void print_metrics(int cycle_ms, const char* run, const scenario::Metrics& m) {
  std::printf(
      "cycle %d ms: %-8s max|th| %.3f deg  resid %.3f deg  overshoot %.2f %%  rise %.3f s  "
      "rms %.4f m/s  dist peak %.4f m/s  stop %.3f m  peak F %.0f N\n",
      cycle_ms, run, m.max_abs_theta_deg, m.residual_sway_deg, m.overshoot_pct, m.rise_time_95_s,
      m.rms_vel_error_mps, m.disturbance_peak_dev_mps, m.stop_distance_m, m.peak_force_n);
}

class CyclePeriod : public ::testing::TestWithParam<int> {};

TEST_P(CyclePeriod, PaperScenarioInLockstepMatchesTheOfflineRunAtTheSamePeriod) {
  const double cycle_s = GetParam() * 1e-3;
  const Runs r = run_at(cycle_s);
  const scenario::Metrics& a = r.offline;
  const scenario::Metrics& b = r.lockstep;
  print_metrics(GetParam(), "offline", a);
  print_metrics(GetParam(), "lockstep", b);

  // One trace row per SYNC, each one cycle of crane time: 15 s of it.
  EXPECT_EQ(r.trace_rows, static_cast<std::size_t>(std::lround(15.0 / cycle_s)));
  EXPECT_NEAR(r.last_row_t_s, 15.0 - cycle_s, 1e-9);
  EXPECT_EQ(r.mpc_failures, 0u);
  EXPECT_EQ(r.expired_plan_ticks, 0u);
  EXPECT_EQ(r.shifted_plan_ticks, 0u);

  // The controller works at this cycle: it reaches alpha = 1 m/s and holds it, and stops.
  EXPECT_LT(a.rise_time_95_s, 1.5);
  EXPECT_LT(a.rms_vel_error_mps, 0.05);
  EXPECT_LT(a.overshoot_pct, 15.0);

  // test_daemon_lockstep's tolerances (quantisation in the devices, the buttons' 3-sample
  // debounce, other noise draws). Times: the press reaches the MPC two debounce samples late,
  // and its first plan comes at the next MPC period boundary, which may then be one MPC period
  // later than the offline run's (at 5 ms the press at 1.000 s falls on a boundary offline, and
  // the lockstep run, seeing it at 1.010 s, plans at 1.025 s).
  using test::near;
  EXPECT_PRED4(near, b.max_abs_theta_deg, a.max_abs_theta_deg, 0.05, 0.10);
  EXPECT_PRED4(near, b.residual_sway_deg, a.residual_sway_deg, 0.05, 0.10);
  EXPECT_PRED4(near, b.overshoot_pct, a.overshoot_pct, 0.5, 0.10);
  const double mpc_period_s = r.mpc_period_s;
  EXPECT_PRED4(near, b.rise_time_95_s, a.rise_time_95_s, 2.0 * cycle_s + mpc_period_s + 0.002, 0.0);
  EXPECT_PRED4(near, b.rms_vel_error_mps, a.rms_vel_error_mps, 0.005, 0.10);
  EXPECT_PRED4(near, b.disturbance_peak_dev_mps, a.disturbance_peak_dev_mps, 0.005, 0.10);
  EXPECT_PRED4(near, b.disturbance_residual_sway_deg, a.disturbance_residual_sway_deg, 0.05, 0.10);
  EXPECT_PRED4(near, b.stop_distance_m, a.stop_distance_m, 0.03, 0.05);
  EXPECT_PRED4(near, b.peak_force_n, a.peak_force_n, 5.0, 0.05);
}

// In velocity mode (CSV) the drive's own loop follows the MPC's velocity: at every cycle the load
// reaches alpha and holds it, the cart never runs faster than limits.cart_velocity_max_mps
// (1.2 m/s) plus the drive loop's overshoot of a velocity step (1.8 % measured; 2.5 % allowed), and
// the sway is left as small as with the daemon's PID (test_daemon_lockstep's bounds for this mode).
TEST_P(CyclePeriod, VelocityModeHoldsTheSpeedWithinTheLimitAtThisPeriod) {
  const double cycle_s = GetParam() * 1e-3;
  scenario::ScenarioFile f = scenario::paper_scenario();
  const double base_s = f.controller.scheme.pid.period_s;
  crane_sim::LockstepOptions o =
      lockstep_at(config::at_cycle_period(f.controller, cycle_s), base_s, cycle_s);
  o.can.drive.mode = drivers::cia402::Mode::kCyclicSynchronousVelocity;
  const crane_sim::LockstepResult l = crane_sim::run_lockstep(o);
  ASSERT_TRUE(l.commissioned);
  const scenario::Metrics m = scenario::compute_metrics(
      l.trace, scenario::metric_windows(o.sim, o.controller.reference_speed_mps, 15.0), {});
  double v_max = 0.0, v_min_cruise = 10.0;
  for (const ctl::TraceRow& row : l.trace) {
    v_max = std::max(v_max, row.cart_vel_mps);
    if (row.t_s > 3.0 && row.t_s < 6.0) v_min_cruise = std::min(v_min_cruise, row.cart_vel_mps);
  }
  std::printf(
      "cycle %d ms, CSV: rise %.3f s, rms %.4f m/s, resid %.3f deg, cart speed max %.3f, "
      "cruise min %.3f m/s\n",
      GetParam(), m.rise_time_95_s, m.rms_vel_error_mps, m.residual_sway_deg, v_max, v_min_cruise);
  EXPECT_LT(m.rise_time_95_s, 1.5);
  EXPECT_LT(m.rms_vel_error_mps, 0.1);
  EXPECT_LT(m.residual_sway_deg, 0.75 * 5.67);
  EXPECT_LT(v_max, 1.2 * 1.025);
  EXPECT_GT(v_min_cruise, 0.9);
}

INSTANTIATE_TEST_SUITE_P(Ms, CyclePeriod, ::testing::Values(1, 2, 5, 10),
                         [](const auto& info) { return std::to_string(info.param) + "ms"; });

TEST(CyclePeriodConfig, MpcPeriodIsTheShortestWholeMultipleNotShorterThanConfigured) {
  EXPECT_NEAR(config::mpc_period_at_cycle(0.024, 0.001), 0.024, 1e-12);
  EXPECT_NEAR(config::mpc_period_at_cycle(0.024, 0.002), 0.024, 1e-12);
  EXPECT_NEAR(config::mpc_period_at_cycle(0.024, 0.005), 0.025, 1e-12);
  EXPECT_NEAR(config::mpc_period_at_cycle(0.024, 0.010), 0.030, 1e-12);
  EXPECT_NEAR(config::mpc_period_at_cycle(0.024, 0.050), 0.050, 1e-12);  // at least one cycle
  // 10 ms of inclinometer delay: 10, 5, 2, 1 cycles.
  EXPECT_EQ(config::delay_steps_at_cycle(10, 0.001, 0.002), 5);
  EXPECT_EQ(config::delay_steps_at_cycle(10, 0.001, 0.005), 2);
  EXPECT_EQ(config::delay_steps_at_cycle(10, 0.001, 0.010), 1);
}

}  // namespace
}  // namespace antisway
