// The paper's section V claims, checked on the offline scenario (nonlinear crane, model mismatch,
// Coulomb friction, +500 N from 9 s): against standard MPC, MPC-PID oscillates less around the set
// point, leaves less residual sway, and rejects the disturbance faster. Margins are in the tests.
#include <gtest/gtest.h>

#include <cmath>

#include "tools/scenario/scenario_runner.hpp"

namespace {

using antisway::control::QpSolverKind;
using antisway::control::SchemeKind;
using namespace antisway::scenario;

ScenarioFile paper_file() {
  return load_scenario_file(std::string(ANTISWAY_SOURCE_DIR) + "/config/paper.yaml");
}

// Mean |payload velocity| from `from` to the end: how far the load is still from rest.
double mean_abs_payload_velocity(const RunResult& r, double from) {
  double s = 0.0;
  int n = 0;
  for (const auto& row : r.trace) {
    if (row.t_s >= from) {
      s += std::abs(row.payload_vel_mps);
      ++n;
    }
  }
  return s / n;
}

class PaperClaims : public ::testing::TestWithParam<bool> {};

TEST_P(PaperClaims, MpcPidBeatsStandardMpc) {
  const bool estimator = GetParam();
  const ScenarioFile f = paper_file();
  const RunResult mpc = run_scenario(f, RunOptions{SchemeKind::kMpc, estimator});
  const RunResult mpc_pid = run_scenario(f, RunOptions{SchemeKind::kMpcPid, estimator});
  const Metrics& a = mpc.metrics;
  const Metrics& b = mpc_pid.metrics;
  // Oscillation around the set point while the button is held (Fig. 6): at most half of MPC's.
  EXPECT_LT(b.rms_vel_error_mps, 0.5 * a.rms_vel_error_mps);
  // MPC-PID reaches the commanded speed; MPC with the unmodelled friction does not reach 95 %.
  EXPECT_TRUE(std::isfinite(b.rise_time_95_s));
  EXPECT_LT(b.rise_time_95_s, 1.5);
  // Residual sway after the release (Fig. 7): at most 75 % of MPC's.
  EXPECT_LT(b.residual_sway_deg, 0.75 * a.residual_sway_deg);
  // Disturbance (Fig. 6 after 9 s): smaller peak deviation and the load nearer rest afterwards.
  EXPECT_LT(b.disturbance_peak_dev_mps, 0.6 * a.disturbance_peak_dev_mps);
  EXPECT_LT(mean_abs_payload_velocity(mpc_pid, 10.0), 0.5 * mean_abs_payload_velocity(mpc, 10.0));
  // Both respect the force limit (11) and every solve reached the optimum.
  EXPECT_LE(a.peak_force_n, 1000.0 + 1e-9);
  EXPECT_LE(b.peak_force_n, 1000.0 + 1e-9);
  EXPECT_EQ(mpc.solve_failures, 0);
  EXPECT_EQ(mpc_pid.solve_failures, 0);
}

INSTANTIATE_TEST_SUITE_P(TrueStateAndEstimate, PaperClaims, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Estimator" : "TrueState"; });

// config/tuned.yaml: antisway's tuning of the same scheme (horizon over one pendulum period, per
// sub-step reference, derivative on the measurement) beats the paper's MPC-PID on the same crane.
TEST_P(PaperClaims, TunedMpcPidBeatsThePapersMpcPid) {
  const bool estimator = GetParam();
  const RunResult paper = run_scenario(paper_file(), RunOptions{SchemeKind::kMpcPid, estimator});
  const RunResult tuned =
      run_scenario(load_scenario_file(std::string(ANTISWAY_SOURCE_DIR) + "/config/tuned.yaml"),
                   RunOptions{SchemeKind::kMpcPid, estimator});
  const Metrics& p = paper.metrics;
  const Metrics& t = tuned.metrics;
  EXPECT_LT(t.residual_sway_deg, 0.6 * p.residual_sway_deg);
  EXPECT_LT(t.disturbance_residual_sway_deg, 0.2 * p.disturbance_residual_sway_deg);
  EXPECT_LT(t.rms_vel_error_mps, 0.8 * p.rms_vel_error_mps);
  EXPECT_LT(t.overshoot_pct, 1.0);
  EXPECT_LT(t.max_abs_theta_deg, p.max_abs_theta_deg);
  EXPECT_LT(t.disturbance_peak_dev_mps, p.disturbance_peak_dev_mps);
  EXPECT_LT(t.stop_distance_m, p.stop_distance_m);
  EXPECT_LT(t.peak_force_n, 0.95 * p.peak_force_n);
  // The price: a slightly slower rise (0.85 s against 0.75 s).
  EXPECT_LT(t.rise_time_95_s, 1.25 * p.rise_time_95_s);
  EXPECT_EQ(tuned.solve_failures, 0);
}

TEST(PaperScenario, CartVelocityBoundHoldsInThePlan) {
  // The MPC constrains the predicted cart velocity (9) to 1.2 m/s; with the stiff loop following
  // it, the real cart stays near that bound too.
  const RunResult r = run_scenario(paper_file(), RunOptions{SchemeKind::kMpcPid, false});
  double vmax = 0.0;
  for (const auto& row : r.trace) vmax = std::max(vmax, std::abs(row.cart_vel_mps));
  EXPECT_LT(vmax, 1.2 * 1.1);
}

TEST(PaperScenario, IpoptAndActiveSetDriveTheSameCrane) {
  ScenarioFile f = paper_file();
  f.controller.scheme.mpc.solver = QpSolverKind::kActiveSet;
  const RunResult fast = run_scenario(f, RunOptions{SchemeKind::kMpcPid, false});
  f.controller.scheme.mpc.solver = QpSolverKind::kIpopt;
  const RunResult ipopt = run_scenario(f, RunOptions{SchemeKind::kMpcPid, false});
  ASSERT_EQ(fast.trace.size(), ipopt.trace.size());
  double max_dev = 0.0;
  for (std::size_t i = 0; i < fast.trace.size(); ++i) {
    max_dev = std::max(max_dev, std::abs(fast.trace[i].force_ff_N - ipopt.trace[i].force_ff_N));
  }
  // Both solve the same QP to 1e-6 relative; the closed loop amplifies differences only mildly.
  EXPECT_LT(max_dev, 1.0);  // N, of feedforward forces up to 1000 N
  EXPECT_NEAR(fast.metrics.residual_sway_deg, ipopt.metrics.residual_sway_deg, 0.01);
}

TEST(PaperScenario, TheSchemesWithoutAntiSwayOrWithShapingBehaveAsExpected) {
  const ScenarioFile f = paper_file();
  const RunResult pid = run_scenario(f, RunOptions{SchemeKind::kPid, false});
  const RunResult zv = run_scenario(f, RunOptions{SchemeKind::kZvPid, false});
  // A velocity step with no anti-sway swings the load by the cart's velocity change over the
  // pendulum's frequency: about 1 m/s / (l wn) = 1 / (1.5 * 2.557) rad = 15 deg; ZV shaping halves
  // each step, so about half of that.
  EXPECT_GT(pid.metrics.max_abs_theta_deg, 12.0);
  EXPECT_LT(zv.metrics.max_abs_theta_deg, 0.65 * pid.metrics.max_abs_theta_deg);
  EXPECT_GT(pid.metrics.overshoot_pct, 50.0);
  EXPECT_FALSE(pid.metrics.mpc_solve_us_median.has_value());
}

}  // namespace
