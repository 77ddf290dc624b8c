// The hoist's rope speed reference: the ramp against a * t, and the soft limits against a rope
// that follows the reference (exactly, and through a first-order speed loop as a drive's) whose
// length is integrated here, independently of the reference's own arithmetic.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "control/hoist_reference.hpp"

namespace antisway::control {
namespace {

constexpr double kT = 0.001;

HoistReferenceConfig config() {
  HoistReferenceConfig c;
  c.rope_length_min_m = 0.5;
  c.rope_length_max_m = 10.0;
  c.speed_max_mps = 0.5;
  c.acceleration_max_mps2 = 0.5;
  c.period_s = kT;
  return c;
}

TEST(HoistReference, RampsAtTheAccelerationToTheSpeedLimitAndBack) {
  HoistReference r(config());
  // 0.5 m/s^2 * 1 ms = 0.5 mm/s per period: 0.25 m/s after 500 periods, 0.5 m/s after 1000.
  for (int i = 0; i < 500; ++i) r.step(HoistCommand::kDown, 5.0);
  EXPECT_NEAR(r.speed_mps(), 0.25, 1e-12);
  for (int i = 0; i < 700; ++i) r.step(HoistCommand::kDown, 5.0);
  EXPECT_NEAR(r.speed_mps(), 0.5, 1e-12);
  EXPECT_EQ(r.limit(), HoistLimit::kNone);
  // Released: back to 0 in 1 s.
  for (int i = 0; i < 999; ++i) r.step(HoistCommand::kNone, 5.0);
  EXPECT_NEAR(r.speed_mps(), 0.0005, 1e-12);
  r.step(HoistCommand::kNone, 5.0);
  EXPECT_NEAR(r.speed_mps(), 0.0, 1e-12);
  // Up is negative (the rope shortens).
  for (int i = 0; i < 100; ++i) r.step(HoistCommand::kUp, 5.0);
  EXPECT_NEAR(r.speed_mps(), -0.05, 1e-12);
}

TEST(HoistReference, ALateTickRampsAsManyPeriods) {
  HoistReference r(config());
  r.step(HoistCommand::kDown, 5.0, 40);
  EXPECT_NEAR(r.speed_mps(), 40 * 0.5 * kT, 1e-12);
}

// Lifting at full speed towards the top: the reference brakes on sqrt(2 * 0.9 a d) and the rope,
// which follows it exactly, comes to rest at the limit, within its millimetre, never past it.
TEST(HoistReference, TheRopeFollowingExactlyStopsAtTheUpperLimit) {
  HoistReference r(config());
  double l = 3.0, previous = 0.0, max_step = 0.0;
  for (int i = 0; i < 20'000; ++i) {
    const double v = r.step(HoistCommand::kUp, l);
    max_step = std::max(max_step, std::abs(v - previous));
    previous = v;
    l += v * kT;
    ASSERT_GE(l, 0.5 - 1e-9) << "past the limit at step " << i;
  }
  EXPECT_LE(l, 0.5 + HoistReference::kAtLimitM + 1e-4);
  EXPECT_EQ(r.speed_mps(), 0.0);
  EXPECT_EQ(r.limit(), HoistLimit::kUpper);
  EXPECT_LE(max_step, 0.5 * kT + 1e-12) << "never more than the acceleration limit";
  // Away from the limit the operator drives as usual.
  r.step(HoistCommand::kDown, l);
  EXPECT_GT(r.speed_mps(), 0.0);
  EXPECT_EQ(r.limit(), HoistLimit::kNone);
}

// The drive's speed loop as a first-order lag (50 ms, a sluggish one): the rope runs a little
// behind the reference, the curve is judged on the measured length, and the rope still stops
// within 1 cm of the lower limit (a 0.5 m/s rope lagging 50 ms is 25 mm behind the reference:
// the curve, judged on the measured length, absorbs most of it; 6.7 mm are left).
TEST(HoistReference, ARopeBehindADriveLagStopsNearTheLowerLimit) {
  HoistReference r(config());
  constexpr double kTau = 0.05;
  double l = 6.0, v_rope = 0.0, deepest = l;
  for (int i = 0; i < 30'000; ++i) {
    const double v = r.step(HoistCommand::kDown, l);
    v_rope += (v - v_rope) * kT / kTau;
    l += v_rope * kT;
    deepest = std::max(deepest, l);
  }
  EXPECT_LE(deepest, 10.0 + 0.01);
  EXPECT_GE(l, 10.0 - 0.01);
  EXPECT_NEAR(v_rope, 0.0, 1e-4);
  EXPECT_EQ(r.limit(), HoistLimit::kLower);
}

TEST(HoistReference, AtOrBeyondALimitNothingMovesTowardsIt) {
  HoistReference r(config());
  r.step(HoistCommand::kUp, 0.5);
  EXPECT_EQ(r.speed_mps(), 0.0);
  EXPECT_EQ(r.limit(), HoistLimit::kUpper);
  r.step(HoistCommand::kUp, 0.3);  // beyond (the hook was lowered by hand, say)
  EXPECT_EQ(r.speed_mps(), 0.0);
  r.step(HoistCommand::kDown, 10.2);
  EXPECT_EQ(r.speed_mps(), 0.0);
  EXPECT_EQ(r.limit(), HoistLimit::kLower);
}

TEST(HoistReference, ANonFiniteLengthRampsTheReferenceToZero) {
  HoistReference r(config());
  for (int i = 0; i < 200; ++i) r.step(HoistCommand::kDown, 5.0);
  const double before = r.speed_mps();
  r.step(HoistCommand::kDown, std::numeric_limits<double>::quiet_NaN());
  EXPECT_NEAR(r.speed_mps(), before - 0.5 * kT, 1e-12);
  r.reset();
  EXPECT_EQ(r.speed_mps(), 0.0);
}

TEST(HoistReference, BadConfigurationIsRefusedByName) {
  HoistReferenceConfig c = config();
  c.rope_length_max_m = 0.4;
  try {
    HoistReference r(c);
    FAIL() << "accepted max below min";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rope_length_max_m"), std::string::npos) << e.what();
  }
  c = config();
  c.acceleration_max_mps2 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(HoistReference{c}, std::invalid_argument);
  c = config();
  c.speed_max_mps = 0.0;
  EXPECT_THROW(HoistReference{c}, std::invalid_argument);
}

}  // namespace
}  // namespace antisway::control
