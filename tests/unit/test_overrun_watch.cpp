// OverrunWatch: a burst of `count` late ticks within the window trips it once; fewer, or the
// same number spread wider than the window, do not. Times are hand-picked.
#include <gtest/gtest.h>

#include <stdexcept>

#include "daemon/core/overrun_watch.hpp"

namespace antisway::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(OverrunWatch, TwentyWithinOneSecondTripOnTheTwentieth) {
  OverrunWatch w(20, 1.0);
  for (int i = 0; i < 19; ++i) EXPECT_FALSE(w.note(i * 50 * kMs)) << i;  // 0 .. 0.90 s
  EXPECT_TRUE(w.note(19 * 50 * kMs));                                    // 0.95 s: 20 in 0.95 s
  EXPECT_TRUE(w.tripped());
  EXPECT_FALSE(w.note(19 * 50 * kMs + kMs));  // once
  EXPECT_EQ(w.overruns(), 21u);
}

TEST(OverrunWatch, TheSameNumberSpreadWiderThanTheWindowOnlyCounts) {
  OverrunWatch w(20, 1.0);
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(w.note(i * 60 * kMs)) << i;  // 20 span 1.14 s
  EXPECT_FALSE(w.tripped());
  EXPECT_EQ(w.overruns(), 100u);
}

TEST(OverrunWatch, ABurstAfterSporadicOverrunsTrips) {
  OverrunWatch w(3, 0.010);
  EXPECT_FALSE(w.note(0));
  EXPECT_FALSE(w.note(500 * kMs));
  EXPECT_FALSE(w.note(1000 * kMs));
  EXPECT_FALSE(w.note(1004 * kMs));  // the last three span 504 ms
  EXPECT_TRUE(w.note(1008 * kMs));   // 1000, 1004, 1008: 8 ms <= 10 ms
}

TEST(OverrunWatch, CountZeroNeverTripsAndABadWindowIsRefused) {
  OverrunWatch w(0, 1.0);
  for (int i = 0; i < 1000; ++i) EXPECT_FALSE(w.note(i));
  EXPECT_THROW(OverrunWatch(5, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::core
