// The crane-family suite's metrics on hand-built traces whose answers are computed by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "tools/scenario/suite_metrics.hpp"

namespace antisway::scenario {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kG = 9.81;
const double kRope = kG / (kPi * kPi);  // pendulum period exactly 2 s

SuiteTimeline one_press_timeline() {
  SuiteTimeline t;
  t.speed_mps = 1.0;
  t.force_limit_n = 1000.0;
  t.rope_length_m = kRope;
  t.gravity_mps2 = kG;
  t.presses = {{1.0, 4.0}};
  return t;
}

// 0..12 s at 1 ms (12001 samples). Press 1-4 s at w = 1 m/s.
//  theta: 0.05 sin(pi (t - 1)) while held (peak 0.05 rad); 0.02 cos(pi (t - 5)) from 4 s to 8 s
//         (period 2 s, amplitude 0.02 rad); 0 from 8 s.
//  cart velocity: 1 m/s while held, then max(0, 0.9995 - 2 (t - 4)) (no sample on the 1 cm/s line);
//         cart position its integral from 0 at 1 s.
//  payload velocity: w + 0.1 over 2-3 s, w otherwise (error 0.1 m/s for 1 s of the counted 2-4 s).
//  force: 500 N over 2-3 s, 0 otherwise (total variation 1000 N).
std::vector<ctl::TraceRow> one_press_trace() {
  std::vector<ctl::TraceRow> tr;
  for (int k = 0; k <= 12000; ++k) {
    ctl::TraceRow r;
    r.t_s = k * 1e-3;
    const double t = r.t_s;
    const bool held = t >= 1.0 && t < 4.0;
    r.w_mps = held ? 1.0 : 0.0;
    r.payload_vel_mps = r.w_mps + ((t >= 2.0 && t < 3.0) ? 0.1 : 0.0);
    if (held)
      r.theta_rad = 0.05 * std::sin(kPi * (t - 1.0));
    else if (t >= 4.0 && t < 8.0)
      r.theta_rad = 0.02 * std::cos(kPi * (t - 5.0));
    r.cart_vel_mps =
        held ? 1.0 : (t >= 4.0 && t < 4.5 ? std::max(0.0, 0.9995 - 2.0 * (t - 4.0)) : 0.0);
    // Its integral: 1 m/s from 1 s, then braking at 2 m/s^2 to rest at 4.49975 s.
    const double braked_s = std::clamp(t - 4.0, 0.0, 0.9995 / 2.0);
    r.cart_pos_m = std::clamp(t - 1.0, 0.0, 3.0) + 0.9995 * braked_s - braked_s * braked_s;
    r.force_N = (t >= 2.0 && t < 3.0) ? 500.0 : 0.0;
    tr.push_back(r);
  }
  return tr;
}

TEST(SuiteMetrics, OnePress) {
  const SuiteMetrics m = compute_suite_metrics(one_press_trace(), one_press_timeline(), {}, 0);
  // Window: 1 s after the release at 4 s, one period (2 s): [5, 7]; half peak-to-peak = 0.02 rad.
  EXPECT_DOUBLE_EQ(m.residual_from_s, 5.0);
  EXPECT_NEAR(m.residual_to_s, 7.0, 1e-12);
  EXPECT_NEAR(m.residual_swing_deg, 0.02 * 180.0 / kPi, 1e-9);              // 1.14592 deg
  EXPECT_NEAR(m.residual_swing_mm, kRope * std::sin(0.02) * 1000.0, 1e-6);  // 19.8779 mm
  EXPECT_NEAR(m.residual_swing_mm, 19.8779, 1e-4);
  // The cart is below 1 cm/s from 4.495 s (v = 0.0095; 0.0115 at 4.494) for good: the window after
  // the stop is [4.495, 6.495], which holds theta = 0.02 at 5 s and -0.02 at 6 s.
  EXPECT_NEAR(m.stopped_s, 4.495, 1e-9);
  EXPECT_NEAR(m.swing_after_stop_mm, 19.8779, 1e-4);
  // From 1 m/s at 2 m/s^2 (0.9995 m/s from the release on): 0.9995^2 / (2 x 2) = 0.24975 m.
  EXPECT_NEAR(m.stop_distance_m, 0.9995 * 0.9995 / 4.0, 1e-9);
  // The swing (19.9 mm) stays above 10 mm at the peaks until 8 s; the cart rested from 4.5 s:
  // settled at 8 s, 4 s after the release.
  EXPECT_NEAR(m.settling_s, 4.0, 1e-9);
  EXPECT_NEAR(m.peak_sway_deg, 0.05 * 180.0 / kPi, 1e-6);  // 2.86479 deg
  // Counted: 2-4 s (the first second of the press skipped); error 0.1 over half of it.
  EXPECT_NEAR(m.rms_speed_error_pct, 100.0 * std::sqrt(0.01 / 2.0), 0.01);  // 7.071 %
  // 1000 N of total variation over 12 s, per 1000 N of force limit.
  EXPECT_NEAR(m.chatter_per_s, 1000.0 / 12.0 / 1000.0, 1e-12);
  EXPECT_FALSE(m.solve_us_median.has_value());
  EXPECT_FALSE(m.solve_us_p99.has_value());
}

TEST(SuiteMetrics, APushCutsTheWindowAndTheSettling) {
  // A push from 6 s, the load swinging 0.05 rad from then on: without the cut the half
  // peak-to-peak over [5, 7] would be (0.05 + 0.02) / 2 = 0.035 rad.
  std::vector<ctl::TraceRow> tr = one_press_trace();
  for (auto& r : tr) {
    if (r.t_s >= 6.0) r.theta_rad = 0.05 * std::sin(kPi * (r.t_s - 6.0));
  }
  SuiteTimeline t = one_press_timeline();
  t.push_starts_s = {0.5, 6.0};  // 0.5 s: a push that started before the release does not cut
  EXPECT_DOUBLE_EQ(t.cut_s(), 6.0);
  const SuiteMetrics m = compute_suite_metrics(tr, t, {}, 0);
  EXPECT_NEAR(m.residual_to_s, 6.0, 1e-12);
  // [5, 6): 0.02 cos(pi (t - 5)) goes from 0.02 at 5 s to -0.02 cos(0.001 pi) at 5.999 s (the
  // sample at 6 s is the push's).
  EXPECT_NEAR(m.residual_swing_deg, 0.5 * (0.02 + 0.02 * std::cos(0.001 * kPi)) * 180.0 / kPi,
              1e-9);
  // The swing is above 10 mm until the push: never settled before it.
  EXPECT_TRUE(std::isnan(m.settling_s));
}

TEST(SuiteMetrics, TheSwingAfterTheStopLeavesTheBrakingOut) {
  // A slow stop: the cart brakes over 4-5.98 s (v = 1 - 0.5 (t - 4), then 0) with the load swinging
  // 0.1 rad; once the cart stands still at 5.98 s the swing is 0.01 rad.
  std::vector<ctl::TraceRow> tr = one_press_trace();
  for (auto& r : tr) {
    if (r.t_s < 4.0) continue;
    const bool braking = r.t_s < 5.98;
    r.cart_vel_mps = braking ? 1.0 - 0.5 * (r.t_s - 4.0) : 0.0;
    r.theta_rad =
        braking ? 0.1 * std::cos(kPi * (r.t_s - 4.0)) : 0.01 * std::cos(kPi * (r.t_s - 5.98));
  }
  const SuiteMetrics m = compute_suite_metrics(tr, one_press_timeline(), {}, 0);
  EXPECT_NEAR(m.stopped_s, 5.98, 1e-9);
  EXPECT_NEAR(m.swing_after_stop_mm, kRope * std::sin(0.01) * 1000.0, 1e-6);  // 9.9394 mm
  // The residual window [5, 7] still holds the braking swing: -0.1 rad at 5 s.
  EXPECT_GT(m.residual_swing_deg, 0.099 * 180.0 / kPi);
}

// A hoist still moving after the stop: the load swings 0.1 rad until the rope stands at 7.5 s,
// 0.01 rad from then on. The residual window starts 1 s after the rope stands, [8.5, 10.5]; the
// swing after the stop from the later of the cart's rest (4.495 s) and the rope's, [7.5, 9.5];
// both measured on the rope the timeline gives (where the hoist left it).
TEST(SuiteMetrics, AMovingRopeDelaysTheWindowsUntilItStands) {
  std::vector<ctl::TraceRow> tr = one_press_trace();
  for (auto& r : tr) {
    if (r.t_s < 4.0) continue;
    r.theta_rad =
        r.t_s < 7.5 ? 0.1 * std::cos(kPi * (r.t_s - 4.0)) : 0.01 * std::cos(kPi * (r.t_s - 7.5));
  }
  SuiteTimeline t = one_press_timeline();
  t.rope_still_s = 7.5;
  const SuiteMetrics m = compute_suite_metrics(tr, t, {}, 0);
  EXPECT_NEAR(m.residual_from_s, 8.5, 1e-12);
  EXPECT_NEAR(m.residual_to_s, 10.5, 1e-12);
  EXPECT_NEAR(m.residual_swing_mm, kRope * std::sin(0.01) * 1000.0, 1e-6);
  EXPECT_NEAR(m.stopped_s, 4.495, 1e-9) << "the cart's rest is still the cart's";
  EXPECT_NEAR(m.swing_after_stop_mm, kRope * std::sin(0.01) * 1000.0, 1e-6);
  EXPECT_EQ(m.rope_length_m, kRope) << "the rope the metrics used, for suite.csv";
  EXPECT_NEAR(m.pendulum_period_s, 2.0, 1e-12);
  // A rope that stood before the release changes nothing: the window is [5, 7] again.
  t.rope_still_s = 2.0;
  EXPECT_NEAR(compute_suite_metrics(tr, t, {}, 0).residual_from_s, 5.0, 1e-12);
}

TEST(SuiteMetrics, TheStopIsTheFinalRest) {
  // Two moves after the release (as a ZV-shaped tap makes): the cart rests 4.5-5.5 s, moves again
  // 5.5-6 s, and rests from 6 s on. The swing after the stop is measured from 6 s: [6, 8].
  std::vector<ctl::TraceRow> tr = one_press_trace();
  for (auto& r : tr) {
    if (r.t_s >= 5.5 && r.t_s < 6.0) r.cart_vel_mps = 0.2;
  }
  const SuiteMetrics m = compute_suite_metrics(tr, one_press_timeline(), {}, 0);
  EXPECT_NEAR(m.stopped_s, 6.0, 1e-9);
  // theta = 0.02 cos(pi (t - 5)): -0.02 at 6 s, +0.02 at 7 s.
  EXPECT_NEAR(m.swing_after_stop_mm, kRope * std::sin(0.02) * 1000.0, 1e-6);
}

TEST(SuiteMetrics, ACreepingCartNeverSettles) {
  std::vector<ctl::TraceRow> tr = one_press_trace();
  for (auto& r : tr) {
    if (r.t_s >= 4.5) r.cart_vel_mps = 0.02;  // 2 cm/s: above the 1 cm/s of rest
  }
  const SuiteMetrics m = compute_suite_metrics(tr, one_press_timeline(), {}, 0);
  EXPECT_TRUE(std::isnan(m.settling_s));
  EXPECT_TRUE(std::isnan(m.stopped_s));
  EXPECT_TRUE(std::isnan(m.swing_after_stop_mm));
  EXPECT_TRUE(std::isnan(m.stop_distance_m));
}

TEST(SuiteMetrics, RestMustLastHalfASecondBeforeTheEnd) {
  std::vector<ctl::TraceRow> tr = one_press_trace();
  for (auto& r : tr) {
    if (r.t_s < 11.6)
      r.cart_vel_mps = std::max(r.cart_vel_mps, 0.02);  // rests from 11.6 s: 0.4 s only
  }
  EXPECT_TRUE(std::isnan(compute_suite_metrics(tr, one_press_timeline(), {}, 0).settling_s));
  for (auto& r : tr) {
    if (r.t_s >= 11.4) r.cart_vel_mps = 0.0;  // rests from 11.4 s: 0.6 s
  }
  EXPECT_NEAR(compute_suite_metrics(tr, one_press_timeline(), {}, 0).settling_s, 11.4 - 4.0, 1e-9);
}

TEST(SuiteMetrics, TheLastReleaseAndEveryPressCount) {
  // A tap 1.0-1.5 s (too short to count for the speed error) and a reversal: forward 3-5 s,
  // backward 5-8 s. Counted: 4-5 s and 6-8 s. Payload velocity error 0.2 over 4-5 s only:
  // rms = sqrt(0.04 * 1 / 3).
  SuiteTimeline t = one_press_timeline();
  t.presses = {{1.0, 1.5}, {3.0, 5.0}, {5.0, 8.0}};
  EXPECT_DOUBLE_EQ(t.last_release_s(), 8.0);
  EXPECT_DOUBLE_EQ(t.first_press_s(), 1.0);
  std::vector<ctl::TraceRow> tr;
  for (int k = 0; k <= 14000; ++k) {
    ctl::TraceRow r;
    r.t_s = k * 1e-3;
    r.w_mps = (r.t_s >= 3.0 && r.t_s < 5.0) ? 1.0 : (r.t_s >= 5.0 && r.t_s < 8.0 ? -1.0 : 0.0);
    r.payload_vel_mps = r.w_mps + ((r.t_s >= 4.0 && r.t_s < 5.0) ? 0.2 : 0.0);
    // 0.1 rad at 1.2 s (during the tap), 0.3 rad at 8.0 s (the release: still "driving"),
    // 0.5 rad at 8.5 s (after the last release: not counted in the peak).
    if (k == 1200) r.theta_rad = 0.1;
    if (k == 8000) r.theta_rad = 0.3;
    if (k == 8500) r.theta_rad = 0.5;
    tr.push_back(r);
  }
  const SuiteMetrics m = compute_suite_metrics(tr, t, {}, 0);
  EXPECT_NEAR(m.rms_speed_error_pct, 100.0 * std::sqrt(0.04 / 3.0), 0.02);  // 11.547 %
  EXPECT_NEAR(m.peak_sway_deg, 0.3 * 180.0 / kPi, 1e-9);
  // Residual window from 9 s: theta is 0 there.
  EXPECT_DOUBLE_EQ(m.residual_from_s, 9.0);
  EXPECT_EQ(m.residual_swing_mm, 0.0);
  EXPECT_NEAR(m.settling_s, 8.501 - 8.0,
              1e-9);  // the swing spike at 8.5 s is the last unquiet sample
}

TEST(SuiteMetrics, OnlyTapsLeaveTheSpeedErrorUndefined) {
  SuiteTimeline t = one_press_timeline();
  t.presses = {{1.0, 1.6}, {3.0, 3.2}};
  EXPECT_TRUE(std::isnan(compute_suite_metrics(one_press_trace(), t, {}, 0).rms_speed_error_pct));
}

TEST(SuiteMetrics, TheTraceEndCutsTheWindow) {
  std::vector<ctl::TraceRow> tr = one_press_trace();
  tr.resize(6001);  // up to 6.0 s
  const SuiteMetrics m = compute_suite_metrics(tr, one_press_timeline(), {}, 0);
  EXPECT_NEAR(m.residual_to_s, 6.0, 1e-12);
  EXPECT_NEAR(m.residual_swing_deg, 0.02 * 180.0 / kPi, 1e-9);
}

TEST(SuiteMetrics, SolveTimesAndNotOptimalCount) {
  const SuiteMetrics m =
      compute_suite_metrics(one_press_trace(), one_press_timeline(), {5, 1, 3, 2, 4}, 2);
  EXPECT_DOUBLE_EQ(*m.solve_us_median, 3.0);
  EXPECT_DOUBLE_EQ(*m.solve_us_p99, 5.0);  // nearest rank: ceil(0.99 * 5) = 5th
  EXPECT_DOUBLE_EQ(*m.solve_us_max, 5.0);
  EXPECT_EQ(m.solves_not_optimal, 2);
  std::vector<double> v;
  for (int i = 200; i >= 1; --i) v.push_back(i);
  EXPECT_DOUBLE_EQ(percentile(v, 99.0), 198.0);  // ceil(198) = 198th of 1..200
  EXPECT_DOUBLE_EQ(percentile(v, 50.0), 100.0);
  EXPECT_THROW(percentile({}, 50.0), std::invalid_argument);
}

TEST(SuiteMetrics, PendulumPeriodAndEmptyTrace) {
  EXPECT_NEAR(one_press_timeline().pendulum_period_s(), 2.0, 1e-12);
  EXPECT_THROW(compute_suite_metrics({}, one_press_timeline(), {}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::scenario
