#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "tools/sim/sensors.hpp"

namespace antisway::sim {
namespace {

TEST(SensorChannel, WithoutNoiseOrDelayQuantisesToTheNearestStep) {
  SensorChannel ch({0.0, 0.01, 0}, 1, "test");
  EXPECT_DOUBLE_EQ(ch.sample(0.0), 0.0);
  EXPECT_DOUBLE_EQ(ch.sample(0.0149), 0.01);
  EXPECT_DOUBLE_EQ(ch.sample(0.0151), 0.02);
  EXPECT_DOUBLE_EQ(ch.sample(-0.0151), -0.02);
  EXPECT_DOUBLE_EQ(ch.sample(1.234), 1.23);
  SensorChannel exact({0.0, 0.0, 0}, 1, "exact");
  EXPECT_EQ(exact.sample(0.123456789), 0.123456789);
}

TEST(SensorChannel, DelaysByExactlyTheConfiguredSamples) {
  for (const int delay : {1, 3, 10}) {
    SensorChannel ch({0.0, 0.0, delay}, 1, "test");
    // Before the first reading has aged `delay` samples, the first reading is repeated.
    for (int k = 0; k < 40; ++k) {
      const double got = ch.sample(static_cast<double>(k));
      EXPECT_EQ(got, static_cast<double>(std::max(0, k - delay)))
          << "delay " << delay << " k " << k;
    }
  }
}

TEST(SensorChannel, ResetForgetsTheHistory) {
  SensorChannel ch({0.0, 0.0, 5}, 1, "test");
  for (int k = 0; k < 20; ++k) ch.sample(1.0);
  ch.reset();
  EXPECT_EQ(ch.sample(7.0), 7.0);
}

TEST(GaussianNoise, HasZeroMeanUnitVarianceAndNormalShape) {
  GaussianNoise noise(2024);
  constexpr int kN = 200000;
  double sum = 0.0, sum_sq = 0.0;
  int within_one = 0, within_two = 0;
  for (int i = 0; i < kN; ++i) {
    const double z = noise.next();
    sum += z;
    sum_sq += z * z;
    within_one += std::abs(z) < 1.0;
    within_two += std::abs(z) < 2.0;
  }
  const double mean = sum / kN;
  const double var = sum_sq / kN - mean * mean;
  // Standard errors at n = 2e5: mean 0.0022, variance 0.0032, fractions ~0.001; bounds are ~5x.
  EXPECT_NEAR(mean, 0.0, 0.011);
  EXPECT_NEAR(var, 1.0, 0.016);
  EXPECT_NEAR(static_cast<double>(within_one) / kN, 0.682689, 0.005);
  EXPECT_NEAR(static_cast<double>(within_two) / kN, 0.954500, 0.0025);
}

TEST(GaussianNoise, SuccessiveValuesAreUncorrelated) {
  GaussianNoise noise(5);
  constexpr int kN = 100000;
  double previous = noise.next(), sum = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double z = noise.next();
    sum += z * previous;
    previous = z;
  }
  EXPECT_NEAR(sum / kN, 0.0, 0.016);  // standard error 0.0032
}

TEST(GaussianNoise, IsDeterministicPerSeed) {
  GaussianNoise a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const double za = a.next();
    EXPECT_EQ(za, b.next());
    differs = differs || za != c.next();
  }
  EXPECT_TRUE(differs);
}

TEST(SensorChannel, NoisyQuantisedReadingsAreStepMultiplesWithTheConfiguredSpread) {
  const double step = 0.01 * kDegToRad, sigma = 0.02 * kDegToRad;
  SensorChannel ch({sigma, step, 0}, 9, "theta");
  constexpr int kN = 100000;
  const double truth = 0.1;
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double r = ch.sample(truth);
    const double steps = r / step;
    ASSERT_NEAR(steps, std::round(steps), 1e-6);
    sum += r - truth;
    sum_sq += (r - truth) * (r - truth);
  }
  // Quantisation adds step^2 / 12 of variance to the noise (sigma = 2 steps: Sheppard's correction
  // is exact to many digits here).
  const double expected_std = std::sqrt(sigma * sigma + step * step / 12.0);
  EXPECT_NEAR(sum / kN, 0.0, 5.0 * expected_std / std::sqrt(kN));
  EXPECT_NEAR(std::sqrt(sum_sq / kN), expected_std, 0.02 * expected_std);
}

TEST(CraneSensors, DefaultsAreThoseOfTheDevices) {
  const SensorParams p;
  EXPECT_DOUBLE_EQ(p.theta.resolution, 0.01 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(p.theta.noise_std, 0.02 * std::numbers::pi / 180.0);
  EXPECT_EQ(p.theta.delay_samples, 10);
  EXPECT_DOUBLE_EQ(p.cart_position.resolution, 1e-5);
  EXPECT_DOUBLE_EQ(p.cart_velocity.noise_std, 1e-3);
}

TEST(CraneSensors, ChannelsCarryTheirOwnQuantitiesAndDelays) {
  SensorParams p;
  p.cart_position = {0.0, 1e-5, 0};
  p.cart_velocity = {0.0, 0.0, 0};
  p.theta = {0.0, 0.0, 2};
  CraneSensors sensors(p);
  std::vector<SensorReadings> out;
  for (int k = 0; k < 5; ++k) {
    PlantState s;
    s.cart_pos_m = 0.123456789 * k;
    s.cart_vel_mps = 0.5 * k;
    s.theta_rad = 0.01 * k;
    out.push_back(sensors.sample(s));
  }
  EXPECT_NEAR(out[3].cart_pos_m, 0.37037, 1e-12);  // 0.370370367 to the nearest 10 um
  EXPECT_EQ(out[3].cart_vel_mps, 1.5);
  EXPECT_EQ(out[4].theta_rad, 0.01 * 2);  // theta of two samples before
  EXPECT_EQ(out[1].theta_rad, 0.0);
}

TEST(CraneSensors, ChannelNoiseStreamsAreIndependentAndSeeded) {
  SensorParams p;
  p.cart_position = {1.0, 0.0, 0};
  p.cart_velocity = {1.0, 0.0, 0};
  p.theta = {1.0, 0.0, 0};
  CraneSensors a(p), b(p);
  p.seed = 2;
  CraneSensors c(p);
  double cross = 0.0;
  bool differs = false;
  constexpr int kN = 50000;
  for (int k = 0; k < kN; ++k) {
    const SensorReadings ra = a.sample(PlantState{});
    const SensorReadings rb = b.sample(PlantState{});
    const SensorReadings rc = c.sample(PlantState{});
    ASSERT_EQ(ra.theta_rad, rb.theta_rad);
    ASSERT_EQ(ra.cart_vel_mps, rb.cart_vel_mps);
    differs = differs || ra.theta_rad != rc.theta_rad;
    cross += ra.cart_vel_mps * ra.theta_rad;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(cross / kN, 0.0, 0.025);  // standard error 0.0045
}

TEST(SensorChannel, OffsetIsAddedBeforeQuantisationAndDelay) {
  // A 0.5 deg mounting offset on a 0.01 deg inclinometer with one sample of delay: reading k is
  // round((theta[k-1] + offset) / step) * step. theta = 0.3 deg reads 0.8 deg; 0.0123 deg + 0.5 deg
  // reads 0.51 deg.
  const double deg = std::numbers::pi / 180.0;
  SensorChannel ch({0.0, 0.01 * deg, 1, 0.5 * deg}, 1, "theta");
  EXPECT_NEAR(ch.sample(0.3 * deg), 0.8 * deg, 1e-12);  // the first reading fills the delay line
  EXPECT_NEAR(ch.sample(0.0123 * deg), 0.8 * deg, 1e-12);
  EXPECT_NEAR(ch.sample(0.0), 0.51 * deg, 1e-12);
  EXPECT_NEAR(ch.sample(0.0), 0.5 * deg, 1e-12);
  EXPECT_THROW(SensorChannel({0.0, 0.0, 0, INFINITY}, 1, "x"), std::invalid_argument);
}

TEST(SensorChannel, RejectsBadParameters) {
  EXPECT_THROW(SensorChannel({-1.0, 0.0, 0}, 1, "x"), std::invalid_argument);
  EXPECT_THROW(SensorChannel({0.0, -1e-3, 0}, 1, "x"), std::invalid_argument);
  EXPECT_THROW(SensorChannel({0.0, 0.0, -1}, 1, "x"), std::invalid_argument);
  EXPECT_THROW(SensorChannel({std::nan(""), 0.0, 0}, 1, "x"), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::sim
