// The PID against closed forms: a ZOH-discretised first-order plant v[k+1] = a v[k] + b u[k] under
// P and PI control is a linear recurrence whose solution is written down here from its poles; the
// filtered derivative's response to a step is a hand-computed geometric sequence; anti-windup is
// compared with a plain clamped PI written out in the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/pid.hpp"

namespace antisway::control {
namespace {

constexpr double kTs = 0.001;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A cart of mass m with viscous friction c, force in, velocity out, held over one period.
struct FirstOrderPlant {
  double a, b;
  FirstOrderPlant(double mass_kg, double friction_ns_per_m)
      : a(std::exp(-kTs * friction_ns_per_m / mass_kg)), b((1.0 - a) / friction_ns_per_m) {}
  double step(double v, double u) const { return a * v + b * u; }
};

PidConfig unsaturated_config() {
  PidConfig c;
  c.output_min = -kInf;
  c.output_max = kInf;
  return c;
}

TEST(Pid, ProportionalOnlyMatchesGeometricClosedForm) {
  PidConfig cfg = unsaturated_config();
  cfg.ti_s = kInf;
  cfg.td_s = 0.0;
  Pid pid(cfg);
  const FirstOrderPlant plant(48.0, 20.0);
  const double w = 1.0, kp = cfg.kp;
  // v[k+1] = (a - b Kp) v[k] + b Kp w: one pole, steady state short of w (no integral).
  const double pole = plant.a - plant.b * kp;
  const double v_ss = plant.b * kp * w / (1.0 - plant.a + plant.b * kp);
  ASSERT_GT(pole, 0.0);
  ASSERT_LT(pole, 1.0);
  double v = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double v_closed = v_ss + (0.0 - v_ss) * std::pow(pole, k);
    ASSERT_NEAR(v, v_closed, 1e-12) << "k=" << k;
    const double u = pid.update(w, v);
    ASSERT_NEAR(u, kp * (w - v_closed), 1e-8) << "k=" << k;
    v = plant.step(v, u);
  }
  EXPECT_NEAR(v, v_ss, 1e-9);  // 3000 steps of pole^k ~ 1e-77: settled
}

// PI: the state (v, I) follows a 2x2 recurrence; v[k] - w = c1 l1^k + c2 l2^k with l1,2 the roots
// of z^2 - (1 + a - b Kp) z + (a - b Kp + b Ki) (forward Euler integral, Ki = Kp Ts / Ti).
void check_pi_against_poles(double ti_s, bool expect_complex_poles) {
  PidConfig cfg = unsaturated_config();
  cfg.ti_s = ti_s;
  cfg.td_s = 0.0;
  Pid pid(cfg);
  const FirstOrderPlant plant(48.0, 20.0);
  const double w = 1.0, kp = cfg.kp, ki = cfg.kp * kTs / ti_s;
  const double trace = 1.0 + plant.a - plant.b * kp;
  const double det = plant.a - plant.b * kp + plant.b * ki;
  const std::complex<double> root = std::sqrt(std::complex<double>(trace * trace / 4.0 - det));
  const std::complex<double> l1 = trace / 2.0 + root, l2 = trace / 2.0 - root;
  ASSERT_EQ(expect_complex_poles, std::abs(l1.imag()) > 1e-9);
  ASSERT_LT(std::abs(l1), 1.0);
  ASSERT_LT(std::abs(l2), 1.0);
  // Initial conditions from the first two samples: v0 = 0, I0 = 0, u0 = Kp w.
  const double e0 = 0.0 - w;
  const double e1 = plant.step(0.0, kp * w) - w;
  const std::complex<double> c1 = (e1 - l2 * e0) / (l1 - l2), c2 = e0 - c1;
  auto v_closed = [&](int k) { return w + (c1 * std::pow(l1, k) + c2 * std::pow(l2, k)).real(); };
  double v = 0.0;
  for (int k = 0; k < 5000; ++k) {
    ASSERT_NEAR(v, v_closed(k), 1e-10) << "k=" << k;
    const double u = pid.update(w, v);
    // The force that moves the closed-form velocity from sample k to k+1.
    const double u_closed = (v_closed(k + 1) - plant.a * v_closed(k)) / plant.b;
    ASSERT_NEAR(u, u_closed, 1e-5) << "k=" << k;
    v = plant.step(v, u);
  }
}

TEST(Pid, PiWithPaperGainsMatchesClosedFormFromRealPoles) { check_pi_against_poles(0.2778, false); }

TEST(Pid, PiWithFastIntegralMatchesClosedFormFromComplexPoles) {
  check_pi_against_poles(0.005, true);
}

TEST(Pid, DerivativeOfErrorStepIsHandComputedGeometricSequence) {
  PidConfig cfg = unsaturated_config();
  cfg.ti_s = kInf;  // P + D only
  Pid pid(cfg);
  pid.reset(0.0, 0.0);
  // Backward Euler of Kp Td s / (1 + s Td/N) at Ts = 1 ms, Td = 5.6 ms, N = 20:
  //   pole = Td / (Td + N Ts) = 0.0056 / 0.0256 = 0.21875
  //   gain = Kp Td N / (Td + N Ts) = 1800 * 0.0056 * 20 / 0.0256 = 201.6 / 0.0256 = 7875
  double expected_d = 7875.0;
  for (int k = 0; k < 20; ++k) {
    const double u = pid.update(1.0, 0.0);
    EXPECT_NEAR(pid.derivative(), expected_d, 1e-9) << "k=" << k;
    EXPECT_NEAR(u, 1800.0 + expected_d, 1e-9) << "k=" << k;
    EXPECT_EQ(pid.proportional(), 1800.0);
    expected_d *= 0.21875;
  }
}

TEST(Pid, DerivativeFilterFasterThanPeriodStaysStableAndMonotone) {
  PidConfig cfg = unsaturated_config();
  cfg.ti_s = kInf;
  cfg.td_s = 1e-4;
  cfg.derivative_filter_n = 100.0;  // Td/N = 1 us, a thousand times below Ts
  Pid pid(cfg);
  pid.reset(0.0, 0.0);
  // Forward Euler would put the pole at 1 - N Ts / Td = -999; backward Euler at
  // Td / (Td + N Ts) = 1e-4 / 0.1001.
  const double pole = 1e-4 / 0.1001;
  pid.update(1.0, 0.0);
  double previous = pid.derivative();
  EXPECT_NEAR(previous, 1800.0 * 1e-4 * 100.0 / 0.1001, 1e-9);
  for (int k = 1; k < 10; ++k) {
    pid.update(1.0, 0.0);
    EXPECT_GE(pid.derivative(), 0.0);
    EXPECT_LT(pid.derivative(), previous);
    EXPECT_NEAR(pid.derivative(), previous * pole, 1e-12);
    previous = pid.derivative();
  }
}

TEST(Pid, DerivativeOnMeasurementIgnoresSetpointStepButActsOnMeasurement) {
  PidConfig cfg = unsaturated_config();
  cfg.ti_s = kInf;
  cfg.derivative_on_measurement = true;
  Pid pid(cfg);
  pid.reset(0.0, 0.0);
  EXPECT_EQ(pid.update(1.0, 0.0), 1800.0);  // setpoint step: P only, no kick
  EXPECT_EQ(pid.derivative(), 0.0);
  // Measurement step 0 -> 0.1: D = -7875 * 0.1 * 0.21875^k.
  double expected_d = -787.5;
  for (int k = 0; k < 10; ++k) {
    const double u = pid.update(1.0, 0.1);
    EXPECT_NEAR(pid.derivative(), expected_d, 1e-9) << "k=" << k;
    EXPECT_NEAR(u, 1800.0 * 0.9 + expected_d, 1e-9) << "k=" << k;
    expected_d *= 0.21875;
  }
}

TEST(Pid, DerivativeOnErrorKicksOnSetpointStep) {
  PidConfig cfg = unsaturated_config();
  cfg.ti_s = kInf;
  Pid pid(cfg);
  pid.reset(0.0, 0.0);
  pid.update(0.5, 0.0);
  EXPECT_NEAR(pid.derivative(), 7875.0 * 0.5, 1e-9);
}

// A plain clamped PI without anti-windup: the reference the anti-windup is compared with.
struct NoAntiWindupPi {
  double kp, ki, lo, hi, integral = 0.0;
  double update(double error) {
    const double u = std::clamp(kp * error + integral, lo, hi);
    integral += ki * error;
    return u;
  }
};

TEST(Pid, AntiWindupBoundsIntegratorAndLeavesSaturationPromptly) {
  PidConfig cfg;  // +-1000 N
  cfg.td_s = 0.0;
  cfg.tracking_time_s = std::sqrt(0.2778 * 0.0056);
  Pid pid(cfg);
  NoAntiWindupPi reference{cfg.kp, cfg.kp * kTs / cfg.ti_s, cfg.output_min, cfg.output_max};
  // Strong friction: 1000 N holds only 0.5 m/s, so a 1 m/s setpoint keeps the output saturated.
  const double friction = 2000.0;
  const FirstOrderPlant plant(48.0, friction);
  const int press = 2000, total = 6000;
  double v = 0.0, v_ref = 0.0;
  int aw_leaves = -1, ref_leaves = -1;
  int aw_last_off = 0, ref_last_off = 0;  // last step outside 0.2 m/s +- 2 %
  double max_abs_integral = 0.0;
  for (int k = 0; k < total; ++k) {
    const double w = k < press ? 1.0 : 0.2;
    const double u = pid.update(w, v);
    const double u_ref = reference.update(w - v_ref);
    if (k < press) {
      max_abs_integral = std::max(max_abs_integral, std::abs(pid.integral()));
    } else {
      if (aw_leaves < 0 && u < cfg.output_max) aw_leaves = k - press;
      if (ref_leaves < 0 && u_ref < cfg.output_max) ref_leaves = k - press;
      if (std::abs(v - 0.2) > 0.004) aw_last_off = k - press;
      if (std::abs(v_ref - 0.2) > 0.004) ref_last_off = k - press;
    }
    if (k == press - 1) {
      EXPECT_EQ(u, cfg.output_max);
      EXPECT_EQ(u_ref, cfg.output_max);
      // Under lasting saturation back-calculation settles where Ki e = (Ts/Tt)(v - u):
      // I = u_max + Tt Kp e / Ti - Kp e, with e = 1 - u_max / c.
      const double e = 1.0 - cfg.output_max / friction;
      const double fixed_point =
          cfg.output_max + cfg.tracking_time_s * cfg.kp * e / cfg.ti_s - cfg.kp * e;
      EXPECT_NEAR(pid.integral(), fixed_point, 1e-6);
      EXPECT_GT(reference.integral, 10.0 * std::abs(fixed_point));  // the wound-up one
    }
    v = plant.step(v, u);
    v_ref = plant.step(v_ref, u_ref);
  }
  EXPECT_LT(max_abs_integral, 1000.0);
  ASSERT_GE(aw_leaves, 0);
  ASSERT_GE(ref_leaves, 0);
  EXPECT_LE(aw_leaves, 5);       // within 5 ms of the reversal
  EXPECT_GE(ref_leaves, 500);    // the wound-up PI sits at the limit for half a second or more
  EXPECT_LT(aw_last_off, 2000);  // the PI's own slow integral mode, not windup
  EXPECT_GT(ref_last_off, aw_last_off + 1000);
  EXPECT_NEAR(v, 0.2, 1e-3);
  std::printf(
      "leaves saturation after %d ms (no anti-windup: %d ms); settles to 2 %% after %d ms "
      "(no anti-windup: %d ms)\n",
      aw_leaves, ref_leaves, aw_last_off, ref_last_off);
}

TEST(Pid, DefaultTrackingTimeIsGeometricMeanOfTiAndTd) {
  Pid pid{PidConfig{}};
  EXPECT_NEAR(pid.tracking_time_s(), std::sqrt(0.2778 * 0.0056), 1e-15);
  PidConfig pi;
  pi.td_s = 0.0;
  EXPECT_NEAR(Pid(pi).tracking_time_s(), 0.2778, 1e-15);
}

TEST(Pid, FeedforwardCountsInSaturation) {
  Pid pid{PidConfig{}};              // paper gains, +-1000 N, Tt = sqrt(Ti Td)
  const double ff = 800.0, e = 0.2;  // ff + Kp e = 1160 N > 1000 N, although Kp e alone is not
  for (int k = 0; k < 3000; ++k) {
    EXPECT_EQ(pid.update(0.3, 0.1, ff), 1000.0) << "k=" << k;
    EXPECT_TRUE(pid.saturated());
  }
  const double tt = std::sqrt(0.2778 * 0.0056);
  const double fixed_point = 1000.0 - ff - 1800.0 * e + tt * 1800.0 * e / 0.2778;
  EXPECT_NEAR(pid.integral(), fixed_point, 1e-6);
  // A PID blind to the feedforward would have integrated 3000 * Ki * e = 3888 N by now and stay at
  // the limit; this one follows the feedforward down at once.
  const double u = pid.update(0.3, 0.1, 0.0);
  EXPECT_FALSE(pid.saturated());
  EXPECT_NEAR(u, 1800.0 * e + fixed_point, 1e-6);

  Pid negative{PidConfig{}};
  EXPECT_EQ(negative.update(0.3, 0.1, -1500.0), -1000.0);  // -1500 + 360
  EXPECT_TRUE(negative.saturated());
}

TEST(Pid, ResetIsBumpless) {
  Pid pid{PidConfig{}};
  pid.reset(0.5, 0.45, 350.0, 100.0);
  EXPECT_NEAR(pid.update(0.5, 0.45, 100.0), 350.0, 1e-12);
  EXPECT_EQ(pid.derivative(), 0.0);
  EXPECT_FALSE(pid.saturated());
  // The next step moves only by what the integral adds: Kp Ts / Ti * e = 1.8 / 0.2778 * 0.05.
  EXPECT_NEAR(pid.update(0.5, 0.45, 100.0), 350.0 + 1.8 / 0.2778 * 0.05, 1e-9);
}

TEST(Pid, ResetWithSetpointStepHasNoDerivativeKick) {
  Pid pid{PidConfig{}};
  pid.reset(1.0, 0.0, 120.0);
  EXPECT_NEAR(pid.update(1.0, 0.0), 120.0, 1e-12);
  EXPECT_EQ(pid.derivative(), 0.0);
}

TEST(Pid, ResetBeyondLimitStartsAtTheLimitNotWoundUp) {
  Pid pid{PidConfig{}};
  pid.reset(0.2, 0.0, 5000.0);
  EXPECT_NEAR(pid.update(0.2, 0.0), 1000.0, 1e-9);
  // Error reverses to -0.2: P drops by 720 N at once (plus the derivative's reaction).
  const double u = pid.update(-0.2, 0.0);
  EXPECT_LT(u, 1000.0 - 700.0);
}

TEST(Pid, ProportionalOnlyResetKeepsBias) {
  PidConfig cfg;
  cfg.ti_s = 0.0;  // integral disabled: the bias of a P controller carries the bumpless start
  cfg.td_s = 0.0;
  Pid pid(cfg);
  pid.reset(0.1, 0.0, 300.0);
  EXPECT_NEAR(pid.update(0.1, 0.0), 300.0, 1e-12);
  EXPECT_NEAR(pid.update(0.2, 0.0), 300.0 + 1800.0 * 0.1, 1e-9);
  EXPECT_NEAR(pid.update(0.2, 0.0), 300.0 + 1800.0 * 0.1, 1e-9);  // no integration
}

TEST(Pid, NonFiniteInputLeavesStateUntouched) {
  Pid fed_nan{PidConfig{}}, clean{PidConfig{}};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 10; ++k) {
    const double w = 0.1 * k;
    const double u = fed_nan.update(w, 0.01 * k);
    EXPECT_EQ(u, clean.update(w, 0.01 * k));
    EXPECT_EQ(fed_nan.update(nan, 0.0), u);
    EXPECT_TRUE(fed_nan.last_update_rejected());
    EXPECT_EQ(fed_nan.update(w, kInf, 0.0), u);
    EXPECT_EQ(fed_nan.update(w, 0.0, nan), u);
  }
  EXPECT_EQ(fed_nan.update(1.0, 0.5), clean.update(1.0, 0.5));
  EXPECT_FALSE(fed_nan.last_update_rejected());
}

void expect_rejected(const std::function<void(PidConfig&)>& spoil, const std::string& name) {
  PidConfig cfg;
  spoil(cfg);
  try {
    Pid pid(cfg);
    ADD_FAILURE() << "accepted a bad " << name;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

TEST(Pid, InvalidParametersThrowNamingTheParameter) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expect_rejected([](PidConfig& c) { c.period_s = 0.0; }, "period_s");
  expect_rejected([&](PidConfig& c) { c.period_s = nan; }, "period_s");
  expect_rejected([](PidConfig& c) { c.kp = -1.0; }, "kp");
  expect_rejected([](PidConfig& c) { c.kp = kInf; }, "kp");
  expect_rejected([&](PidConfig& c) { c.ti_s = nan; }, "ti_s");
  expect_rejected([](PidConfig& c) { c.td_s = -0.001; }, "td_s");
  expect_rejected([](PidConfig& c) { c.derivative_filter_n = 0.0; }, "derivative_filter_n");
  expect_rejected([](PidConfig& c) { c.output_min = 2000.0; }, "output_min");
  expect_rejected([&](PidConfig& c) { c.output_max = nan; }, "output_max");
  expect_rejected([&](PidConfig& c) { c.tracking_time_s = nan; }, "tracking_time_s");
  EXPECT_NO_THROW(Pid{PidConfig{}});
  PidConfig no_integral;
  no_integral.ti_s = kInf;
  EXPECT_NO_THROW(Pid{no_integral});
}

}  // namespace
}  // namespace antisway::control
