// Frozen-inclinometer detection, on a 1 kHz loop (tick k at k ms), with the default settings:
// frozen once the value has been bit-identical for 0.5 s AND the cart velocity changed by 0.1 m/s
// over that span. The ticks at which that first holds are worked out by hand in each test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "daemon/core/inclinometer_watch.hpp"

namespace antisway::core {
namespace {

constexpr std::int64_t kTickNs = 1'000'000;
constexpr double kAngle = 0.0123;

// Runs ticks [from, to) and returns the first tick at which update() reports frozen (-1: none).
// `every` is the sample interval in ticks (samples on k % every == 0).
int first_frozen(InclinometerWatch& w, int from, int to, int every,
                 const std::function<double(int)>& angle, const std::function<double(int)>& vel) {
  for (int k = from; k < to; ++k) {
    if (w.update(k * kTickNs, k % every == 0, angle(k), vel(k))) return k;
  }
  return -1;
}

double constant_angle(int) { return kAngle; }
// 1.5 m/s^2 from tick `start`: +1.5 mm/s per tick, so 0.1 m/s more after 67 ticks
// (66 * 0.0015 = 0.099, 67 * 0.0015 = 0.1005), 1 m/s after 667.
std::function<double(int)> ramp_from(int start) {
  return [start](int k) { return k < start ? 0.0 : std::min(1.0, 0.0015 * (k - start)); };
}

TEST(InclinometerWatch, RejectsNonPositiveSettings) {
  const double bad[] = {0.0, -0.5, std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity()};
  for (double b : bad) {
    try {
      InclinometerWatch w(InclinometerWatchConfig{b, 0.1});
      ADD_FAILURE() << "accepted frozen_after_s = " << b;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("frozen_after_s"), std::string::npos) << e.what();
    }
    try {
      InclinometerWatch w(InclinometerWatchConfig{0.5, b});
      ADD_FAILURE() << "accepted frozen_velocity_change_mps = " << b;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("frozen_velocity_change_mps"), std::string::npos)
          << e.what();
    }
  }
}

TEST(InclinometerWatch, HangingLoadAtRestIsNeverFrozen) {
  InclinometerWatch w;
  // Ten seconds of one value with the cart still (a little velocity noise, far below 0.1 m/s, and
  // a non-finite velocity now and then, which is ignored).
  auto jitter = [](int k) {
    if (k % 997 == 0) return std::numeric_limits<double>::quiet_NaN();
    return 0.002 * std::sin(0.1 * k);
  };
  EXPECT_EQ(first_frozen(w, 0, 10000, 1, constant_angle, jitter), -1);
  EXPECT_NEAR(w.unchanged_for_s(), 9.999, 1e-9);  // samples at 0 ms and 9999 ms
  EXPECT_LT(w.velocity_change_mps(), 0.0041);
  EXPECT_FALSE(w.frozen());
}

// Value constant from tick 0, ramp from tick 0: the velocity condition holds from tick 67, the
// 0.5 s from tick 500 (samples at 0 and 500 ms): frozen at tick 500, not before.
TEST(InclinometerWatch, ConstantValueWhileAcceleratingFreezesWhenTheSpanIsLongEnough) {
  InclinometerWatch w;
  EXPECT_EQ(first_frozen(w, 0, 2000, 1, constant_angle, ramp_from(0)), 500);
  EXPECT_TRUE(w.frozen());
  EXPECT_NEAR(w.unchanged_for_s(), 0.5, 1e-12);
  EXPECT_NEAR(w.velocity_change_mps(), 0.75, 1e-12);  // 500 * 0.0015
}

// Value constant from tick 0, cart still until tick 600, then the ramp: the span is long enough
// from tick 500, the velocity has changed by 0.1 m/s at tick 667: frozen at 667.
TEST(InclinometerWatch, ConstantValueFreezesWhenTheVelocityHasChangedEnough) {
  InclinometerWatch w;
  EXPECT_EQ(first_frozen(w, 0, 2000, 1, constant_angle, ramp_from(600)), 667);
}

// Samples every 10 ticks (100 Hz): frozen is judged on sample ticks only (evidence: the value is
// known to be unchanged up to the latest sample). The first case still trips at tick 500 (a
// sample); the second at the first sample after 667, tick 670. The velocity between samples counts.
TEST(InclinometerWatch, SamplesEveryTenTicksAreJudgedOnSampleTicks) {
  InclinometerWatch a;
  EXPECT_EQ(first_frozen(a, 0, 2000, 10, constant_angle, ramp_from(0)), 500);
  InclinometerWatch b;
  EXPECT_EQ(first_frozen(b, 0, 2000, 10, constant_angle, ramp_from(600)), 670);
  EXPECT_NEAR(b.unchanged_for_s(), 0.67, 1e-12);
  // The whole velocity change happens between two samples (ticks 601..609 jump to 1 m/s): seen.
  InclinometerWatch c;
  auto jump = [](int k) { return k > 600 ? 1.0 : 0.0; };
  EXPECT_EQ(first_frozen(c, 0, 2000, 10, constant_angle, jump), 610);
}

// A different value restarts both the span and the velocity range.
TEST(InclinometerWatch, AChangingValueResets) {
  InclinometerWatch w;
  // The value changes at tick 400 and then stays: span from 400, velocity range from
  // v(400) = 0.6 m/s, 0.1 m/s more at tick 467; 0.5 s at tick 900.
  auto changes_at_400 = [](int k) { return k < 400 ? kAngle : kAngle + 1e-4; };
  EXPECT_EQ(first_frozen(w, 0, 2000, 1, changes_at_400, ramp_from(0)), 900);

  // Once frozen, the next different value clears it at once.
  auto changes_at_1000 = [](int k) { return k < 1000 ? kAngle + 1e-4 : kAngle; };
  EXPECT_TRUE(w.frozen());
  EXPECT_FALSE(w.update(1000 * kTickNs, true, changes_at_1000(1000), 1.0));
  EXPECT_EQ(w.unchanged_for_s(), 0.0);

  // A value that changes on every sample is never frozen, whatever the cart does.
  InclinometerWatch moving;
  auto sway = [](int k) { return 0.02 * std::sin(0.0026 * k); };
  EXPECT_EQ(first_frozen(moving, 0, 5000, 1, sway, ramp_from(0)), -1);

  // Velocity changes from before the value last changed do not count: the cart reaches 1 m/s by
  // tick 667 while the reading changes every sample, then cruises with a constant reading.
  InclinometerWatch cruise;
  auto settles_at_700 = [](int k) { return k < 700 ? 1e-5 * k : kAngle; };
  EXPECT_EQ(first_frozen(cruise, 0, 10000, 1, settles_at_700, ramp_from(0)), -1);
  EXPECT_NEAR(cruise.unchanged_for_s(), 9.299, 1e-9);
}

TEST(InclinometerWatch, ResetForgetsValueAndVelocityRange) {
  InclinometerWatch w;
  ASSERT_EQ(first_frozen(w, 0, 2000, 1, constant_angle, ramp_from(0)), 500);
  w.reset();
  EXPECT_FALSE(w.frozen());
  EXPECT_EQ(w.unchanged_for_s(), 0.0);
  EXPECT_EQ(w.velocity_change_mps(), 0.0);
  // Same value as before the reset: it counts from the first sample after it (tick 501), and
  // the range from v(501) = 0.7515 m/s; still ramping, 0.1 m/s more by 568, 0.5 s at 1001.
  EXPECT_EQ(first_frozen(w, 501, 3000, 1, constant_angle, ramp_from(0)), 1001);
}

TEST(InclinometerWatch, OtherSettingsMoveTheTrippingTick) {
  // 0.2 s and 0.3 m/s: the velocity condition (0.0015 * 200 = 0.3, 0.0015 * 201 > 0.3) binds.
  InclinometerWatch w(InclinometerWatchConfig{0.2, 0.3});
  const int k = first_frozen(w, 0, 2000, 1, constant_angle, ramp_from(0));
  // 200 * 0.0015 is 0.3 within rounding; either side is honest, nothing before 200 or after 201.
  EXPECT_GE(k, 200);
  EXPECT_LE(k, 201);
}

TEST(InclinometerWatch, UpdateDoesNotAllocate) {
  namespace ac = rt::alloc_counter;
  ASSERT_NE(ac::coverage(), ac::Coverage::kNone) << "the allocation hooks are linked in";
  InclinometerWatch w;
  int frozen_ticks = 0;
  const ac::Scope scope;
  for (int k = 0; k < 5000; ++k) {
    const double angle = k < 2500 ? 1e-5 * k : kAngle;
    frozen_ticks += w.update(k * kTickNs, k % 10 == 0, angle, 0.0015 * (k % 1000)) ? 1 : 0;
    if (k == 4000) w.reset();
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_GT(frozen_ticks, 0);
}

}  // namespace
}  // namespace antisway::core
