// Drive units <-> SI, against hand-computed numbers for a cart with a 10:1 gear on a 0.1 m wheel.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "drivers/devices/drive_scaling.hpp"

namespace antisway::drivers {
namespace {

DriveScalingConfig cart() {
  DriveScalingConfig c;
  c.counts_per_motor_revolution = 4096;
  c.gear_ratio = 10;
  c.wheel_radius_m = 0.1;
  c.rated_torque_mnm = 2000;  // 2 Nm
  return c;
}

TEST(DriveScaling, CountsPerMetreFromGearAndWheel) {
  // One wheel revolution = 2 pi 0.1 m = 10 motor revolutions = 40960 counts.
  const DriveScaling s(cart());
  EXPECT_NEAR(s.counts_per_metre(), 40960 / (0.2 * std::numbers::pi), 1e-9);
  EXPECT_NEAR(s.position_m(40960), 0.2 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(s.velocity_mps(-40960), -0.2 * std::numbers::pi, 1e-12);
}

TEST(DriveScaling, ExplicitCountsPerMetreWins) {
  DriveScalingConfig c = cart();
  c.counts_per_metre = 100000;
  const DriveScaling s(c);
  EXPECT_DOUBLE_EQ(s.position_m(250000), 2.5);
  EXPECT_EQ(s.position_counts(-1.5).value, -150000);
  EXPECT_EQ(s.velocity_units(0.5).value, 50000);
}

TEST(DriveScaling, VelocityUnitScalesCountsPerSecond) {
  DriveScalingConfig c = cart();
  c.counts_per_metre = 100000;
  c.velocity_unit_counts_per_s = 0.1;  // the drive reports in 0.1 counts/s
  const DriveScaling s(c);
  EXPECT_DOUBLE_EQ(s.velocity_mps(10000), 0.01);
  EXPECT_EQ(s.velocity_units(0.01).value, 10000);
}

TEST(DriveScaling, TorquePerMilleToForce) {
  // 1000 per mille = 2 Nm at the motor = 20 Nm at the wheel = 200 N at r = 0.1 m.
  const DriveScaling s(cart());
  EXPECT_NEAR(s.force_n(1000), 200.0, 1e-12);
  EXPECT_NEAR(s.force_n(-250), -50.0, 1e-12);
  EXPECT_NEAR(s.newton_per_per_mille(), 0.2, 1e-15);
  EXPECT_EQ(s.torque_per_mille(50.0).value, 250);
  EXPECT_EQ(s.torque_per_mille(-0.31).value, -2);  // -1.55 rounds to nearest
  EXPECT_NEAR(s.motor_torque_nm(200.0), 2.0, 1e-12);
}

TEST(DriveScaling, GearEfficiencyReducesForce) {
  DriveScalingConfig c = cart();
  c.gear_efficiency = 0.9;
  const DriveScaling s(c);
  EXPECT_NEAR(s.force_n(1000), 180.0, 1e-12);
  EXPECT_EQ(s.torque_per_mille(180.0).value, 1000);
}

TEST(DriveScaling, InvertDirectionFlipsEverySign) {
  DriveScalingConfig c = cart();
  c.counts_per_metre = 1000;
  c.invert_direction = true;
  const DriveScaling s(c);
  EXPECT_DOUBLE_EQ(s.position_m(1000), -1.0);
  EXPECT_DOUBLE_EQ(s.velocity_mps(1000), -1.0);
  EXPECT_NEAR(s.force_n(1000), -200.0, 1e-12);
  EXPECT_EQ(s.position_counts(1.0).value, -1000);
  EXPECT_EQ(s.torque_per_mille(200.0).value, -1000);
}

TEST(DriveScaling, SaturatesInsteadOfOverflowing) {
  const DriveScaling s(cart());
  const auto t = s.torque_per_mille(1e6);
  EXPECT_EQ(t.value, 32767);
  EXPECT_EQ(t.status, ConversionStatus::kSaturated);
  EXPECT_EQ(s.torque_per_mille(-1e6).value, -32768);
  const auto v = s.velocity_units(1e9);
  EXPECT_EQ(v.value, std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(v.status, ConversionStatus::kSaturated);
  EXPECT_EQ(s.position_counts(-std::numeric_limits<double>::infinity()).value,
            std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(saturate_to_i16(32767.4).status, ConversionStatus::kOk);
  EXPECT_EQ(saturate_to_i16(32767.6).status, ConversionStatus::kSaturated);
  EXPECT_EQ(saturate_to_i32(-2147483648.0).status, ConversionStatus::kOk);
}

TEST(DriveScaling, NanIsAnErrorResult) {
  const DriveScaling s(cart());
  const auto t = s.torque_per_mille(std::nan(""));
  EXPECT_EQ(t.status, ConversionStatus::kNotANumber);
  EXPECT_EQ(t.value, 0);
  EXPECT_FALSE(t.ok());
  EXPECT_EQ(s.velocity_units(std::nan("")).status, ConversionStatus::kNotANumber);
  EXPECT_EQ(s.position_counts(std::nan("")).status, ConversionStatus::kNotANumber);
}

TEST(DriveScaling, RejectsMissingOrBadScaling) {
  DriveScalingConfig c = cart();
  c.counts_per_motor_revolution = 0;
  EXPECT_THROW(DriveScaling{c}, std::invalid_argument);
  c = cart();
  c.rated_torque_mnm = 0;
  try {
    DriveScaling{c};
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0x6076"), std::string::npos) << e.what();
  }
  c = cart();
  c.wheel_radius_m = std::nan("");
  EXPECT_THROW(DriveScaling{c}, std::invalid_argument);
  c = cart();
  c.counts_per_metre = -5;
  EXPECT_THROW(DriveScaling{c}, std::invalid_argument);
}

}  // namespace
}  // namespace antisway::drivers
