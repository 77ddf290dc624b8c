// Scenario metrics against traces whose metrics are known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "daemon/ctl/trace_csv.hpp"
#include "tools/scenario/metrics.hpp"

namespace {

using antisway::ctl::TraceRow;
using antisway::scenario::MetricWindows;

constexpr double kPi = std::numbers::pi;

// Payload velocity: ramp 0 -> 1.1 m/s over 1-2 s, back to 1.0 at 3 s, 1.0 until 6 s, ramp to 0 at 7
// s; theta: 2 deg sine 7-9 s, 0.5 deg sine 12-15 s; cart stops at 7.2 s; force peaks at -800 N.
std::vector<TraceRow> synthetic_trace() {
  std::vector<TraceRow> tr;
  double x = 0.0;
  for (int k = 0; k < 15000; ++k) {
    TraceRow r;
    r.t_s = k * 1e-3;
    const double t = r.t_s;
    r.w_mps = (t >= 1.0 && t < 6.0) ? 1.0 : 0.0;
    if (t < 1.0)
      r.payload_vel_mps = 0.0;
    else if (t < 2.0)
      r.payload_vel_mps = 1.1 * (t - 1.0);
    else if (t < 3.0)
      r.payload_vel_mps = 1.1 - 0.1 * (t - 2.0);
    else if (t < 6.0)
      r.payload_vel_mps = 1.0;
    else if (t < 7.0)
      r.payload_vel_mps = 1.0 - (t - 6.0);
    else
      r.payload_vel_mps = 0.0;
    if (t >= 9.5 && t < 10.0) r.payload_vel_mps = -0.3;  // disturbance deviation
    r.cart_vel_mps = (t < 7.2) ? r.payload_vel_mps : 0.0;
    x += r.cart_vel_mps * 1e-3;
    r.cart_pos_m = x;
    if (t >= 7.0 && t <= 9.0) r.theta_rad = 2.0 * kPi / 180.0 * std::sin(2 * kPi * (t - 7.0));
    if (t >= 12.0) r.theta_rad = 0.5 * kPi / 180.0 * std::sin(2 * kPi * (t - 12.0));
    r.force_N = (t > 3.0 && t < 3.01) ? -800.0 : 100.0;
    tr.push_back(r);
  }
  return tr;
}

TEST(Metrics, KnownTrace) {
  const auto tr = synthetic_trace();
  const auto m = antisway::scenario::compute_metrics(tr, MetricWindows{}, {3.0, 1.0, 2.0, 10.0});
  EXPECT_NEAR(m.max_abs_theta_deg, 2.0, 1e-3);
  EXPECT_NEAR(m.residual_sway_deg, 2.0, 1e-3);
  EXPECT_NEAR(m.overshoot_pct, 10.0, 0.2);
  EXPECT_NEAR(m.rise_time_95_s, 0.95 / 1.1, 2e-3);
  // error over 2-6 s: (0.1 - 0.1 (t-2)) on 2-3 s, zero after: rms^2 = (1/4) * 0.01/3
  EXPECT_NEAR(m.rms_vel_error_mps, std::sqrt(0.01 / 3.0 / 4.0), 1e-3);
  EXPECT_NEAR(m.disturbance_peak_dev_mps, 0.3, 1e-9);
  EXPECT_NEAR(m.disturbance_residual_sway_deg, 0.5, 1e-3);
  // release at 6 s with v = 1 - (t - 6): travel to 6.99 s (|v| < 0.01) is 0.5 m minus a sliver
  EXPECT_NEAR(m.stop_distance_m, 0.5, 2e-3);
  EXPECT_DOUBLE_EQ(m.peak_force_n, 800.0);
  ASSERT_TRUE(m.mpc_solve_us_median.has_value());
  EXPECT_DOUBLE_EQ(*m.mpc_solve_us_median, 2.5);
  EXPECT_DOUBLE_EQ(*m.mpc_solve_us_max, 10.0);
}

TEST(Metrics, JsonHasExactlyTheKeysAndNullWithoutMpc) {
  const auto m = antisway::scenario::compute_metrics(synthetic_trace(), MetricWindows{}, {});
  const std::string j = antisway::scenario::metrics_json(m);
  for (const char* k :
       {"max_abs_theta_deg", "residual_sway_deg", "overshoot_pct", "rise_time_95_s",
        "rms_vel_error_mps", "disturbance_peak_dev_mps", "disturbance_residual_sway_deg",
        "stop_distance_m", "peak_force_n", "mpc_solve_us_median", "mpc_solve_us_max"}) {
    EXPECT_NE(j.find(std::string("\"") + k + "\": "), std::string::npos) << k;
  }
  EXPECT_NE(j.find("\"mpc_solve_us_median\": null"), std::string::npos);
  std::size_t colons = 0;
  for (char c : j) colons += c == ':';
  EXPECT_EQ(colons, 11u);
}

// The file's text for values set by hand: six significant digits, the keys in this order, a
// metric without a window (NaN) and the absent MPC figures as null.
TEST(Metrics, JsonTextForHandSetValues) {
  antisway::scenario::Metrics m;
  m.max_abs_theta_deg = 12.75213;
  m.residual_sway_deg = 0.8091654;
  m.overshoot_pct = 9.0;
  m.rise_time_95_s = 0.713;
  m.rms_vel_error_mps = 0.02024951;
  m.disturbance_peak_dev_mps = std::nan("");
  m.disturbance_residual_sway_deg = 0.0;
  m.stop_distance_m = 1234567.0;
  m.peak_force_n = 1000.0;
  m.mpc_solve_us_max = 61.775;
  EXPECT_EQ(antisway::scenario::metrics_json(m),
            "{\n"
            "  \"max_abs_theta_deg\": 12.7521,\n"
            "  \"residual_sway_deg\": 0.809165,\n"
            "  \"overshoot_pct\": 9.0,\n"
            "  \"rise_time_95_s\": 0.713,\n"
            "  \"rms_vel_error_mps\": 0.0202495,\n"
            "  \"disturbance_peak_dev_mps\": null,\n"
            "  \"disturbance_residual_sway_deg\": 0.0,\n"
            "  \"stop_distance_m\": 1234570.0,\n"
            "  \"peak_force_n\": 1000.0,\n"
            "  \"mpc_solve_us_median\": null,\n"
            "  \"mpc_solve_us_max\": 61.775\n"
            "}\n");
}

// The legends of the plots name the scheme and the estimator from these two keys.
TEST(Metrics, JsonWithTheRunsLabelStartsWithSchemeAndEstimator) {
  antisway::scenario::Metrics m;
  m.max_abs_theta_deg = 1.5;
  const antisway::scenario::RunLabel with{"mpc-pid", true}, without{"zv-pid", false};
  EXPECT_TRUE(antisway::scenario::metrics_json(m, &with).starts_with(
      "{\n  \"scheme\": \"mpc-pid\",\n  \"estimator\": \"kalman\",\n"
      "  \"max_abs_theta_deg\": 1.5,\n"));
  EXPECT_TRUE(antisway::scenario::metrics_json(m, &without)
                  .starts_with("{\n  \"scheme\": \"zv-pid\",\n  \"estimator\": \"none\",\n"));
}

TEST(Trace, CsvRoundTrip) {
  const auto tr = synthetic_trace();
  const std::string path = "/tmp/antisway_trace_test.csv";
  antisway::ctl::write_trace_csv(path, tr);
  const auto back = antisway::ctl::read_trace_csv(path);
  std::remove(path.c_str());
  ASSERT_EQ(back.size(), tr.size());
  EXPECT_NEAR(back[2500].payload_vel_mps, tr[2500].payload_vel_mps, 1e-8);
  EXPECT_NEAR(back[7500].theta_rad, tr[7500].theta_rad, 1e-10);
  EXPECT_NEAR(back[14999].t_s, 14.999, 1e-9);
}

}  // namespace
