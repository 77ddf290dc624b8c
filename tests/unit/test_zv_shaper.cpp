// The ZV shaper and the pendulum mode against ZV theory and a finely integrated linear pendulum
// whose suspension point follows the shaped velocity.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/crane_params.hpp"
#include "control/pendulum_mode.hpp"
#include "control/rope_shaper.hpp"
#include "control/zv_shaper.hpp"

namespace antisway::control {
namespace {

constexpr double kTs = 0.001;
constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ZvShaper, AmplitudesAndDelayFollowTheFormulas) {
  const double wn = 2.5, zeta = 0.05;
  ZvShaper shaper(wn, zeta, kTs);
  const double k = std::exp(-zeta * kPi / std::sqrt(1.0 - zeta * zeta));
  EXPECT_NEAR(shaper.first_amplitude(), 1.0 / (1.0 + k), 1e-15);
  EXPECT_NEAR(shaper.second_amplitude(), k / (1.0 + k), 1e-15);
  EXPECT_NEAR(shaper.exact_delay_s(), kPi / (wn * std::sqrt(1.0 - zeta * zeta)), 1e-15);
  EXPECT_EQ(shaper.delay_samples(), 1258u);  // 1.25821 s rounds to 1.258 s
  EXPECT_NEAR(shaper.delay_s(), 1.258, 1e-12);
}

TEST(ZvShaper, UndampedShaperSplitsInHalvesHalfAPeriodApart) {
  ZvShaper shaper(kPi, 0.0, kTs);  // period 2 s
  EXPECT_EQ(shaper.first_amplitude(), 0.5);
  EXPECT_EQ(shaper.delay_samples(), 1000u);
}

TEST(ZvShaper, DelayIsRoundedToTheNearestPeriod) {
  // delay = pi / wn: choose wn for 10.4 ms and 10.6 ms.
  EXPECT_EQ(ZvShaper(kPi / 0.0104, 0.0, kTs).delay_samples(), 10u);
  EXPECT_EQ(ZvShaper(kPi / 0.0106, 0.0, kTs).delay_samples(), 11u);
  EXPECT_EQ(ZvShaper(kPi / 0.0001, 0.0, kTs).delay_samples(), 1u);  // never below one period
}

TEST(ZvShaper, StepGivesTwoStepStaircase) {
  const PendulumMode mode = pendulum_mode(CraneParams{});
  ZvShaper shaper(mode.natural_frequency_rad_s, mode.damping_ratio, kTs);
  const std::size_t n = shaper.delay_samples();
  const double a1 = shaper.first_amplitude();
  EXPECT_NEAR(a1 + shaper.second_amplitude(), 1.0, 1e-15);
  EXPECT_GT(a1, 0.5);  // damping makes the first impulse the larger one
  for (std::size_t k = 0; k < 3 * n; ++k) {
    const double out = shaper.update(2.0);
    ASSERT_NEAR(out, k < n ? 2.0 * a1 : 2.0, 1e-12) << "k=" << k;
  }
  // And back down in the same two steps.
  for (std::size_t k = 0; k < 2 * n; ++k) {
    ASSERT_NEAR(shaper.update(0.0), k < n ? 2.0 * (1.0 - a1) : 0.0, 1e-12) << "k=" << k;
  }
}

TEST(ZvShaper, ResetHoldsTheValue) {
  ZvShaper shaper(2.0, 0.01, kTs);
  shaper.reset(0.7);
  for (int k = 0; k < 3000; ++k) ASSERT_NEAR(shaper.update(0.7), 0.7, 1e-15);
}

TEST(ZvShaper, InvalidParametersThrowNamingThem) {
  auto message = [](double wn, double zeta, double ts) {
    try {
      ZvShaper s(wn, zeta, ts);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(0.0, 0.1, kTs).find("natural_frequency_rad_s"), std::string::npos);
  EXPECT_NE(message(NAN, 0.1, kTs).find("natural_frequency_rad_s"), std::string::npos);
  EXPECT_NE(message(2.0, 1.0, kTs).find("damping_ratio"), std::string::npos);
  EXPECT_NE(message(2.0, -0.1, kTs).find("damping_ratio"), std::string::npos);
  EXPECT_NE(message(2.0, 0.1, 0.0).find("period_s"), std::string::npos);
}

// Linear pendulum under a prescribed suspension point: th'' = -2 zeta wn th' - wn^2 th - x''/l.
struct LinearPendulum {
  double wn, zeta, length_m;
  double theta = 0.0, theta_dot = 0.0;

  void advance(double accel_mps2, double dt) {
    auto f = [&](double th, double thd) {
      return -2.0 * zeta * wn * thd - wn * wn * th - accel_mps2 / length_m;
    };
    const double k1x = theta_dot, k1v = f(theta, theta_dot);
    const double k2x = theta_dot + 0.5 * dt * k1v, k2v = f(theta + 0.5 * dt * k1x, k2x);
    const double k3x = theta_dot + 0.5 * dt * k2v, k3v = f(theta + 0.5 * dt * k2x, k3x);
    const double k4x = theta_dot + dt * k3v, k4v = f(theta + dt * k3x, k4x);
    theta += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
    theta_dot += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  }
  // Amplitude of the free damped oscillation through the current state.
  double envelope() const {
    const double wd = wn * std::sqrt(1.0 - zeta * zeta);
    const double quadrature = (theta_dot + zeta * wn * theta) / wd;
    return std::hypot(theta, quadrature);
  }
};

// The cart follows the velocity command with a 1 ms ramp per sample (a stiff drive); 10 RK4
// sub-steps per sample. Returns the sway envelope at end_s after a velocity step of 1 m/s at t = 0.
template <typename Command>
double residual_sway(const PendulumMode& truth, double length_m, Command command, double end_s) {
  LinearPendulum pendulum{truth.natural_frequency_rad_s, truth.damping_ratio, length_m};
  constexpr int kSubsteps = 10;
  double previous_v = 0.0;
  const int samples = static_cast<int>(std::lround(end_s / kTs));
  for (int k = 0; k < samples; ++k) {
    const double v = command(1.0);
    const double accel = (v - previous_v) / kTs;
    for (int s = 0; s < kSubsteps; ++s) pendulum.advance(accel, kTs / kSubsteps);
    previous_v = v;
  }
  return pendulum.envelope();
}

// ZV theory: impulses A_i at t_i leave, relative to one unit impulse, the vibration
// |sum A_i exp(zeta wn t_i) exp(-i wd t_i)| (both measured at the same later time).
double theoretical_ratio(const PendulumMode& truth, const ZvShaper& shaper) {
  const double wd =
      truth.natural_frequency_rad_s * std::sqrt(1.0 - truth.damping_ratio * truth.damping_ratio);
  const double t2 = shaper.delay_s();
  const std::complex<double> sum =
      shaper.first_amplitude() +
      shaper.second_amplitude() *
          std::exp(truth.damping_ratio * truth.natural_frequency_rad_s * t2) *
          std::exp(std::complex<double>(0.0, -wd * t2));
  return std::abs(sum);
}

double shaped_to_unshaped(const PendulumMode& truth, double length_m, const ZvShaper& design) {
  ZvShaper shaper = design;
  const double end_s = 6.0;
  const double unshaped = residual_sway(
      truth, length_m, [](double v) { return v; }, end_s);
  const double shaped = residual_sway(
      truth, length_m, [&](double v) { return shaper.update(v); }, end_s);
  return shaped / unshaped;
}

TEST(ZvShaper, ShapedVelocityStepLeavesNearZeroSway) {
  const CraneParams crane;
  const PendulumMode mode = pendulum_mode(crane);
  const ZvShaper shaper(mode.natural_frequency_rad_s, mode.damping_ratio, kTs);
  const double ratio = shaped_to_unshaped(mode, crane.rope_length_m, shaper);
  EXPECT_LT(ratio, 0.05);
  // Only the rounding of the delay is left: at most A2 wd Ts / 2.
  EXPECT_LT(ratio, 0.5 * mode.natural_frequency_rad_s * kTs / 2.0 * 1.05);
  EXPECT_NEAR(ratio, theoretical_ratio(mode, shaper), 2e-5);
  // The unshaped step's sway is the textbook v / (l wd) ~ 0.26 rad before damping: the simulation
  // is live.
  EXPECT_GT(residual_sway(
                mode, crane.rope_length_m, [](double v) { return v; }, 0.1),
            0.25);
}

TEST(ZvShaper, TenPercentFrequencyErrorLeavesAboutSixteenPercent) {
  const CraneParams crane;
  const PendulumMode truth = pendulum_mode(crane);
  for (double true_over_design : {1.1, 0.9}) {
    const ZvShaper shaper(truth.natural_frequency_rad_s / true_over_design, truth.damping_ratio,
                          kTs);
    const double ratio = shaped_to_unshaped(truth, crane.rope_length_m, shaper);
    EXPECT_NEAR(ratio, theoretical_ratio(truth, shaper), 2e-4) << true_over_design;
    // Undamped ZV: |cos(pi/2 * w/w_design)| = cos(0.45 pi) = 0.1564 at +-10 %.
    EXPECT_NEAR(ratio, std::abs(std::cos(kPi / 2.0 * true_over_design)), 5e-3) << true_over_design;
  }
}

// follow(): the second impulse read further back in the history kept, no restart. With a ramp
// u(k) = k as input the output is a1 k + a2 (k - L) for the delay L in force, so each delay can be
// read off the output.
TEST(ZvShaper, FollowKeepsTheHistoryAndReadsTheNewDelay) {
  ZvShaper shaper(kPi, 0.0, kTs, 3.0);  // undamped: halves, 1000 samples; room for 3000
  ASSERT_EQ(shaper.delay_samples(), 1000u);
  double out = 0.0;
  for (int k = 0; k < 2500; ++k) out = shaper.update(k);
  EXPECT_DOUBLE_EQ(out, 0.5 * 2499 + 0.5 * (2499 - 1000));
  ASSERT_TRUE(shaper.follow(kPi / 2.0, 0.0));  // period 4 s: 2000 samples
  EXPECT_EQ(shaper.delay_samples(), 2000u);
  EXPECT_DOUBLE_EQ(shaper.update(2500), 0.5 * 2500 + 0.5 * (2500 - 2000)) << "no restart";
  ASSERT_TRUE(shaper.follow(kPi / 0.75, 0.0));  // 750 samples
  EXPECT_DOUBLE_EQ(shaper.update(2501), 0.5 * 2501 + 0.5 * (2501 - 750));
  // Past the ring's wrap (3000 samples) the history still reads back correctly.
  for (int k = 2502; k < 7000; ++k) out = shaper.update(k);
  EXPECT_DOUBLE_EQ(out, 0.5 * 6999 + 0.5 * (6999 - 750));
  // retune() restarts instead: the held value on both impulses.
  ASSERT_TRUE(shaper.retune(kPi, 0.0, 7.0));
  EXPECT_DOUBLE_EQ(shaper.update(7.0), 7.0);
}

TEST(ZvShaper, FollowBeyondTheRoomHoldsTheLongestAndRefusesBadModes) {
  ZvShaper shaper(kPi, 0.0, kTs);  // no extra room: 1000 samples
  EXPECT_FALSE(shaper.follow(kPi / 2.0, 0.0));
  EXPECT_EQ(shaper.delay_samples(), 1000u) << "the longest the room holds";
  const double zeta = 0.1;
  EXPECT_FALSE(shaper.follow(kPi / 3.0, zeta));
  const double k = std::exp(-zeta * kPi / std::sqrt(1.0 - zeta * zeta));
  EXPECT_NEAR(shaper.second_amplitude(), k / (1.0 + k), 1e-15) << "the new mode's amplitudes";
  ASSERT_TRUE(shaper.follow(kPi / 0.5, 0.0));
  for (double wn : {0.0, -1.0, kNaN}) EXPECT_FALSE(shaper.follow(wn, 0.0)) << wn;
  for (double z : {1.0, -0.1, kNaN}) EXPECT_FALSE(shaper.follow(kPi, z)) << z;
  EXPECT_EQ(shaper.delay_samples(), 500u) << "unchanged by a refused mode";
}

// The rope shaper of the paper's crane (1.5 m, Cp = 0.1): room for 4 x 1.5 = 6 m of rope, whose
// delay is pi / sqrt(9.81 / 6) = 2.45692 s (zeta ~ 1e-4 changes it by 1e-8 s): 2457 samples;
// 7 m (2.65383 s) does not fit in the room of 1.01 x 2.45692 s = 2.48149 s: 2481 samples.
TEST(RopeShaper, FollowsThePendulumOfTheRopeNow) {
  const CraneParams crane;
  ZvShaper shaper = make_rope_shaper(crane, kTs);
  EXPECT_EQ(shaper.delay_samples(), 1228u);  // pi / sqrt(9.81 / 1.5) = 1.22847 s
  ASSERT_TRUE(follow_rope(shaper, crane, 6.0));
  EXPECT_EQ(shaper.delay_samples(), 2457u);
  EXPECT_FALSE(follow_rope(shaper, crane, 7.0));
  EXPECT_EQ(shaper.delay_samples(), 2481u);
  ASSERT_TRUE(follow_rope(shaper, crane, 1.5));
  for (double bad : {0.0, -1.0, kNaN, kInf}) EXPECT_FALSE(follow_rope(shaper, crane, bad));
  EXPECT_EQ(shaper.delay_samples(), 1228u);
  // A hoist's longest rope beyond 4x: room for it. 10 m: pi / sqrt(9.81 / 10) = 3.17188 s.
  ZvShaper hoisted = make_rope_shaper(crane, kTs, 10.0);
  EXPECT_TRUE(follow_rope(hoisted, crane, 10.0));
  EXPECT_EQ(hoisted.delay_samples(), 3172u);
}

// A rope hoisted from 1.5 m to 3 m before the operator's step: the shaper told the new rope
// cancels its sway; the one left on 1.5 m leaves |cos(pi/2 sqrt(1.5 / 3))| = 0.446 of the
// unshaped sway (undamped ZV theory, frequency ratio 0.707).
TEST(RopeShaper, TheFollowedShaperCancelsTheSwayOfTheHoistedRope) {
  const CraneParams configured;
  CraneParams hoisted = configured;
  hoisted.rope_length_m = 3.0;
  const PendulumMode truth = pendulum_mode(hoisted);
  ZvShaper fixed = make_rope_shaper(configured, kTs);
  ZvShaper followed = make_rope_shaper(configured, kTs);
  // The rope moves while the input is still 0: the history it keeps is the same either way.
  for (int k = 0; k < 3000; ++k) {
    fixed.update(0.0);
    followed.update(0.0);
    follow_rope(followed, configured, 1.5 + 1.5 * k / 2999.0);
  }
  EXPECT_LT(shaped_to_unshaped(truth, 3.0, followed), 0.01);
  EXPECT_NEAR(shaped_to_unshaped(truth, 3.0, fixed), std::abs(std::cos(kPi / 2.0 * std::sqrt(0.5))),
              0.01);
}

TEST(PendulumMode, PaperCraneHandComputed) {
  const PendulumMode mode = pendulum_mode(CraneParams{});
  // sqrt(9.81 / 1.5) = sqrt(6.54); zeta = 0.1 / (2 * 10 * 1.5^2 * wn) = 0.1 / (45 wn).
  EXPECT_NEAR(mode.natural_frequency_rad_s, 2.5573423705088842, 1e-12);
  EXPECT_NEAR(mode.damping_ratio, 0.1 / (45.0 * 2.5573423705088842), 1e-15);
}

// Free decay of the paper's equation (1), second row, with the cart held at constant velocity:
// mp l th'' + (Cp / l) th' + mp g th = 0. Period and log decrement measured from the simulation.
TEST(PendulumMode, MatchesFreeDecayOfEquationOne) {
  CraneParams crane;
  crane.rope_damping_nms_per_rad = 20.0;  // enough damping to measure
  const double mp = crane.payload_mass_kg, l = crane.rope_length_m,
               cp = crane.rope_damping_nms_per_rad;
  double th = 0.05, thd = 0.0;
  const double dt = 1e-5;
  auto accel = [&](double x, double v) {
    return -((cp / l) * v + mp * crane.gravity_mps2 * x) / (mp * l);
  };
  double prev_thd = thd, t = 0.0;
  std::vector<double> peak_times, peak_values;
  while (peak_times.size() < 4) {
    const double k1x = thd, k1v = accel(th, thd);
    const double k2x = thd + 0.5 * dt * k1v, k2v = accel(th + 0.5 * dt * k1x, k2x);
    const double k3x = thd + 0.5 * dt * k2v, k3v = accel(th + 0.5 * dt * k2x, k3x);
    const double k4x = thd + dt * k3v, k4v = accel(th + dt * k3x, k4x);
    th += dt / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    thd += dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    t += dt;
    if (prev_thd > 0.0 && thd <= 0.0) {  // a positive peak of th
      peak_times.push_back(t);
      peak_values.push_back(th);
    }
    prev_thd = thd;
  }
  const double damped_period = (peak_times[3] - peak_times[1]) / 2.0;
  const double log_decrement = std::log(peak_values[1] / peak_values[3]) / 2.0;
  const PendulumMode mode = pendulum_mode(crane);
  const double z = mode.damping_ratio;
  EXPECT_NEAR(damped_period, 2.0 * kPi / (mode.natural_frequency_rad_s * std::sqrt(1 - z * z)),
              1e-4);
  EXPECT_NEAR(log_decrement, 2.0 * kPi * z / std::sqrt(1 - z * z), 1e-3);
}

TEST(PendulumMode, RejectsImpossibleParameters) {
  CraneParams crane;
  crane.rope_length_m = 0.0;
  try {
    pendulum_mode(crane);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rope_length_m"), std::string::npos);
  }
  crane = CraneParams{};
  crane.rope_damping_nms_per_rad = -1.0;
  EXPECT_THROW(pendulum_mode(crane), std::invalid_argument);
  crane = CraneParams{};
  crane.payload_mass_kg = -1.0;
  EXPECT_THROW(pendulum_mode(crane), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::control

namespace antisway::control {
namespace {

TEST(ZvShaper, RetunedIsTheShaperOfTheNewModeWithoutAllocating) {
  // Retuned from the 1.5 m rope's mode to the 3 m rope's, the shaper answers a step exactly as one
  // built for 3 m: A1 for the new half period, then the whole step.
  CraneParams short_rope;
  CraneParams long_rope;
  long_rope.rope_length_m = 3.0;
  const PendulumMode a = pendulum_mode(short_rope);
  const PendulumMode b = pendulum_mode(long_rope);
  ZvShaper retuned(a.natural_frequency_rad_s, a.damping_ratio, 1e-3, 2.0);
  ZvShaper built(b.natural_frequency_rad_s, b.damping_ratio, 1e-3);
  ASSERT_TRUE(retuned.retune(b.natural_frequency_rad_s, b.damping_ratio, 0.5));
  built.reset(0.5);
  EXPECT_EQ(retuned.delay_samples(), built.delay_samples());
  EXPECT_DOUBLE_EQ(retuned.first_amplitude(), built.first_amplitude());
  EXPECT_DOUBLE_EQ(retuned.exact_delay_s(), built.exact_delay_s());
  for (std::size_t k = 0; k < 3 * built.delay_samples(); ++k) {
    ASSERT_DOUBLE_EQ(retuned.update(1.0), built.update(1.0)) << k;
  }
  // No room for a delay over max_delay_s (2 s: a 16 m rope's 4 s period), nor a bad mode:
  // nothing changes.
  long_rope.rope_length_m = 20.0;
  const PendulumMode c = pendulum_mode(long_rope);
  EXPECT_FALSE(retuned.retune(c.natural_frequency_rad_s, c.damping_ratio, 0.0));
  EXPECT_FALSE(retuned.retune(-1.0, 0.0, 0.0));
  EXPECT_FALSE(retuned.retune(1.0, 1.0, 0.0));
  EXPECT_EQ(retuned.delay_samples(), built.delay_samples());
  EXPECT_DOUBLE_EQ(retuned.update(1.0), 1.0);  // still the 3 m shaper at its steady input
}

}  // namespace
}  // namespace antisway::control
