// RopeLengthEstimator against swings whose rope length is known: the closed-form free swing of
// the linear pendulum (th = A cos(wn t), wn = sqrt(g / l)) and the nonlinear crane driven by its
// cart, seen through a quantised, noisy, delayed inclinometer. The bar: the frequency of
// a simulated free swing to 1 %.

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <stdexcept>

#include "control/rope_length_estimator.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::control {
namespace {

constexpr double kG = 9.81;
constexpr double kDt = 0.001;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

RopeLengthEstimatorConfig configured(double nominal_m, int delay_samples = 0) {
  RopeLengthEstimatorConfig c;
  c.period_s = kDt;
  c.gravity_mps2 = kG;
  c.nominal_length_m = nominal_m;
  c.theta_delay_samples = delay_samples;
  return c;
}

// A free swing about `bias_rad` with the cart at rest.
RopeLengthEstimator free_swing(double true_m, double nominal_m, double amplitude_rad,
                               double bias_rad, double seconds) {
  RopeLengthEstimator e(configured(nominal_m));
  const double wn = std::sqrt(kG / true_m);
  for (int k = 0; k < static_cast<int>(seconds / kDt); ++k) {
    e.update(0.0, bias_rad + amplitude_rad * std::cos(wn * k * kDt));
  }
  return e;
}

TEST(RopeLengthEstimator, FindsTheFrequencyOfAFreeSwingOnARopeLongerThanConfigured) {
  // 2.5 m against the configured 1.5 m: wn = 1.981 rad/s, not 2.557.
  const RopeLengthEstimator e = free_swing(2.5, 1.5, 2.0 * kDeg, 0.0, 30.0);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.length_m(), 2.5, 0.01 * 2.5);
  EXPECT_NEAR(e.natural_frequency_rad_s(), std::sqrt(kG / 2.5), 0.01 * std::sqrt(kG / 2.5));
}

TEST(RopeLengthEstimator, FindsAShorterRopeToo) {
  const RopeLengthEstimator e = free_swing(0.9, 1.5, 1.0 * kDeg, 0.0, 30.0);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.length_m(), 0.9, 0.01 * 0.9);
}

TEST(RopeLengthEstimator, AnInclinometerOffsetDoesNotMoveTheEstimate) {
  // A 0.5 deg mounting offset is a constant: the regression's intercept takes it.
  const RopeLengthEstimator e = free_swing(2.5, 1.5, 2.0 * kDeg, 0.5 * kDeg, 30.0);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.length_m(), 2.5, 0.01 * 2.5);
}

TEST(RopeLengthEstimator, ALoadAtRestGivesNoEstimateAndKeepsTheNominalRope) {
  RopeLengthEstimator e(configured(1.5));
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02 * kDeg);
  for (int k = 0; k < 30'000; ++k) e.update(noise(rng) * 0.05, noise(rng));
  EXPECT_FALSE(e.valid());
  EXPECT_FALSE(e.has_estimate());
  EXPECT_EQ(e.length_m(), 1.5);
}

TEST(RopeLengthEstimator, TheEstimateIsHeldOnceTheSwingHasDiedOut) {
  // 2.5 m, the swing decaying with a damping ratio of 0.05: after 90 s it is e^-8.9 of its 2 deg.
  RopeLengthEstimator e(configured(1.5));
  const double wn = std::sqrt(kG / 2.5), zeta = 0.05;
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  for (int k = 0; k < 90'000; ++k) {
    const double t = k * kDt;
    e.update(0.0, 2.0 * kDeg * std::exp(-zeta * wn * t) * std::cos(wd * t));
    if (k == 10'000) {
      ASSERT_TRUE(e.valid());
    }
  }
  EXPECT_FALSE(e.valid());
  EXPECT_TRUE(e.has_estimate());
  EXPECT_NEAR(e.length_m(), 2.5, 0.01 * 2.5);
}

// The nonlinear crane (Lagrange's equations, l = 1.8 m, the controller told 1.5 m) driven by
// its cart, forward then back, measured as the daemon measures it: the angle quantised to
// 0.01 deg with 0.02 deg of noise and 10 ms late, the drive's velocity with 1 mm/s of noise.
TEST(RopeLengthEstimator, FindsTheRopeWhileTheCartDrivesThroughAQuantisedNoisyLateSensor) {
  sim::PlantParams p;
  p.crane.rope_length_m = 1.8;
  p.crane.cart_mass_kg = 49.4;
  sim::NonlinearCrane crane(p);
  crane.reset(sim::PlantState{});
  const int delay = 10;
  RopeLengthEstimator e(configured(1.5, delay));
  std::mt19937 rng(7);
  std::normal_distribution<double> theta_noise(0.0, 0.02 * kDeg), velocity_noise(0.0, 1e-3);
  std::deque<double> theta_line(delay, 0.0);
  const double resolution = 0.01 * kDeg;
  for (int k = 0; k < 40'000; ++k) {
    const double t = k * kDt;
    const double force = t < 1.0                   ? 50.0
                         : (t >= 6.0 && t < 8.0)   ? -50.0
                         : (t >= 13.0 && t < 14.0) ? 50.0
                                                   : 0.0;
    crane.step(force, 0.0, kDt);
    const sim::PlantState& s = crane.state();
    theta_line.push_back(std::round((s.theta_rad + theta_noise(rng)) / resolution) * resolution);
    const double theta_measured = theta_line.front();
    theta_line.pop_front();
    e.update(s.cart_vel_mps + velocity_noise(rng), theta_measured);
  }
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.length_m(), 1.8, 0.01 * 1.8);
}

TEST(RopeLengthEstimator, NonFiniteSamplesAreSkipped) {
  RopeLengthEstimator e(configured(1.5));
  const double wn = std::sqrt(kG / 2.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 30'000; ++k) {
    e.update(k % 97 == 0 ? nan : 0.0, k % 89 == 0 ? nan : 2.0 * kDeg * std::cos(wn * k * kDt));
  }
  ASSERT_TRUE(e.valid());
  EXPECT_TRUE(std::isfinite(e.length_m()));
  // Skipped samples shift the phase of the swing the filter sees: a coarser bound.
  EXPECT_NEAR(e.length_m(), 2.0, 0.05 * 2.0);
}

TEST(RopeLengthEstimator, RefusesAConfigurationThatCannotWork) {
  RopeLengthEstimatorConfig c = configured(1.5);
  c.nominal_length_m = 0.0;
  EXPECT_THROW(RopeLengthEstimator{c}, std::invalid_argument);
  c = configured(1.5);
  c.period_s = -1.0;
  EXPECT_THROW(RopeLengthEstimator{c}, std::invalid_argument);
  c = configured(1.5);
  c.theta_delay_samples = -1;
  EXPECT_THROW(RopeLengthEstimator{c}, std::invalid_argument);
  c = configured(1.5);
  c.max_length_factor = 0.1;
  EXPECT_THROW(RopeLengthEstimator{c}, std::invalid_argument);
}

}  // namespace
}  // namespace antisway::control
