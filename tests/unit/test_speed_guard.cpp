// The speed guard against hand-made velocity sequences: the limit plus the margin in both
// directions, the hold time, stale samples, one report per episode until re-armed, and the clamp.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <stdexcept>

#include "daemon/core/speed_guard.hpp"

namespace antisway::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;

SpeedGuardConfig config() {
  SpeedGuardConfig c;
  c.velocity_min_mps = -1.0;
  c.velocity_max_mps = 1.2;
  c.margin_mps = 0.1;
  c.hold_s = 0.005;
  return c;
}

TEST(SpeedGuard, FaultAfterTheHoldTimeAboveLimitPlusMargin) {
  SpeedGuard g(config());
  EXPECT_EQ(g.check(0, 1.3, true), nullptr);  // at limit + margin: not beyond
  for (int i = 1; i <= 5; ++i) EXPECT_EQ(g.check(i * kMs, 1.31, true), nullptr) << i;
  EXPECT_EQ(g.check(5 * kMs + 1, 1.31, true), nullptr);  // 5 ms since the first sample beyond
  const char* r = g.check(6 * kMs, 1.31, true);
  ASSERT_NE(r, nullptr);
  EXPECT_STREQ(r,
               "cart over speed (velocity actual beyond the limit + safety.overspeed_margin_mps)");
  EXPECT_EQ(g.check(7 * kMs, 1.5, true), nullptr);  // reported once
  g.rearm();
  EXPECT_EQ(g.check(8 * kMs, 1.5, true), nullptr);
  EXPECT_NE(g.check(13 * kMs, 1.5, true), nullptr);
}

TEST(SpeedGuard, BackwardLimitIsItsOwn) {
  SpeedGuard g(config());
  for (int i = 0; i <= 10; ++i) EXPECT_EQ(g.check(i * kMs, -1.05, true), nullptr);  // -1 - 0.1
  EXPECT_EQ(g.check(11 * kMs, -1.2, true), nullptr);
  EXPECT_NE(g.check(16 * kMs, -1.2, true), nullptr);
}

// What a fault reset is refused for: the speed that would trip the guard (limits -1.0 and 1.2 m/s,
// margin 0.1), or no number at all.
TEST(SpeedGuard, BeyondTheLimitIsWhatWouldTripIt) {
  const SpeedGuard g(config());
  EXPECT_FALSE(g.beyond_limit(0.0));
  EXPECT_FALSE(g.beyond_limit(1.3));  // at limit + margin
  EXPECT_TRUE(g.beyond_limit(1.31));
  EXPECT_TRUE(g.beyond_limit(2.7));  // the soak's pushed free cart
  EXPECT_FALSE(g.beyond_limit(-1.1));
  EXPECT_TRUE(g.beyond_limit(-1.11));
  EXPECT_TRUE(g.beyond_limit(std::numeric_limits<double>::quiet_NaN()));
}

// A fault reset waits for the cart to be within the limits themselves (-1.0 and 1.2 m/s): the
// margin is left for the enable, while nothing holds the cart.
TEST(SpeedGuard, AResetWaitsForTheLimitsThemselves) {
  const SpeedGuard g(config());
  EXPECT_FALSE(g.too_fast_to_reset(0.0));
  EXPECT_FALSE(g.too_fast_to_reset(1.2));
  EXPECT_TRUE(g.too_fast_to_reset(1.21));
  EXPECT_TRUE(g.too_fast_to_reset(1.279));  // the soak's, accepted before: 1.304 m/s after
  EXPECT_FALSE(g.too_fast_to_reset(-1.0));
  EXPECT_TRUE(g.too_fast_to_reset(-1.01));
  EXPECT_TRUE(g.too_fast_to_reset(std::numeric_limits<double>::quiet_NaN()));
}

TEST(SpeedGuard, ASampleBackInsideRestartsTheHoldAndStaleSamplesDoNotCount) {
  SpeedGuard g(config());
  EXPECT_EQ(g.check(0, 2.0, true), nullptr);
  EXPECT_EQ(g.check(4 * kMs, 1.0, true), nullptr);  // back inside: a noisy sample
  EXPECT_EQ(g.check(5 * kMs, 2.0, true), nullptr);
  EXPECT_EQ(g.check(9 * kMs, 2.0, true), nullptr);
  EXPECT_EQ(g.check(20 * kMs, 2.0, false), nullptr);  // stale: not judged
  EXPECT_NE(g.check(21 * kMs, 2.0, true), nullptr);
  EXPECT_NEAR(g.worst_excess_mps(), 0.7, 1e-12);
}

TEST(SpeedGuard, ClampsSetpointsToTheLimits) {
  SpeedGuardConfig c = config();
  c.force_min_n = -500;
  c.force_max_n = 800;
  const SpeedGuard g(c);
  bool clamped = false;
  EXPECT_DOUBLE_EQ(g.clamp_velocity(1.5, clamped), 1.2);
  EXPECT_TRUE(clamped);
  EXPECT_DOUBLE_EQ(g.clamp_velocity(-3.0, clamped), -1.0);
  EXPECT_TRUE(clamped);
  EXPECT_DOUBLE_EQ(g.clamp_velocity(0.7, clamped), 0.7);
  EXPECT_FALSE(clamped);
  EXPECT_DOUBLE_EQ(g.clamp_force(900, clamped), 800);
  EXPECT_TRUE(clamped);
  EXPECT_DOUBLE_EQ(g.clamp_force(-501, clamped), -500);
  EXPECT_TRUE(clamped);
}

TEST(SpeedGuard, RefusesInconsistentLimits) {
  SpeedGuardConfig c = config();
  c.velocity_min_mps = 2.0;
  EXPECT_THROW(SpeedGuard{c}, std::invalid_argument);
  c = config();
  c.margin_mps = -0.1;
  EXPECT_THROW(SpeedGuard{c}, std::invalid_argument);
}

}  // namespace
}  // namespace antisway::core
