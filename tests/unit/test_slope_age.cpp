// SlopeAge: the SYNC a slope answers, from its receive stamp against the SYNCs' send times
// (hand-written SYNC timelines, 1 ms apart unless said).
#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>

#include "daemon/core/slope_age.hpp"

using antisway::core::SlopeAge;

namespace {
constexpr std::int64_t kMs = 1'000'000;
std::uint64_t at(std::int64_t ns) { return static_cast<std::uint64_t>(ns); }
}  // namespace

TEST(SlopeAge, AnAnswerAfterTheLastSyncIsZeroEachSyncSinceOneMore) {
  SlopeAge a(2);
  EXPECT_EQ(a.max_age(), 2);
  for (int k = 1; k <= 5; ++k) a.sync_sent(k * kMs);  // SYNCs at 1..5 ms; the ring holds 3..5
  EXPECT_EQ(a.age(at(5 * kMs + 300'000)), 0);         // the last SYNC's answer
  EXPECT_EQ(a.age(at(5 * kMs)), 0);                   // stamped at the SYNC's own time (lockstep)
  EXPECT_EQ(a.age(at(5 * kMs - 1)), 1);               // just before it: the SYNC at 4 ms
  EXPECT_EQ(a.age(at(4 * kMs + 500'000)), 1);
  EXPECT_EQ(a.age(at(3 * kMs + 500'000)), 2);
  EXPECT_EQ(a.age(at(2 * kMs + 500'000)), 3);  // before every SYNC remembered: too old
  EXPECT_EQ(a.age(at(0)), 3);
}

// A stall: the SYNCs are as far apart as the ticks that sent them, and the age counts SYNCs, not
// time. A slope 4 ms old that answers the SYNC before the stall is of age 0.
TEST(SlopeAge, AStallBetweenSyncsIsNoAge) {
  SlopeAge a(2);
  a.sync_sent(10 * kMs);
  a.sync_sent(11 * kMs);
  a.sync_sent(15 * kMs);  // after a 4 ms stall
  EXPECT_EQ(a.age(at(15 * kMs + 200'000)), 0);
  EXPECT_EQ(a.age(at(11 * kMs + 200'000)), 1);  // the SYNC before the stall
  EXPECT_EQ(a.age(at(10 * kMs + 200'000)), 2);
}

TEST(SlopeAge, BeforeTheRingIsFullASlopeOlderThanEverySyncCountsThemAll) {
  SlopeAge a(3);
  EXPECT_EQ(a.age(at(5 * kMs)), 0);  // no SYNC yet
  a.sync_sent(10 * kMs);
  a.sync_sent(11 * kMs);
  EXPECT_EQ(a.age(at(9 * kMs)), 2);
  EXPECT_EQ(a.age(at(10 * kMs + 1)), 1);
}

TEST(SlopeAge, WithoutHistoryOnlyTheLastSyncsAnswerIsUsable) {
  SlopeAge a(0);
  a.sync_sent(kMs);
  a.sync_sent(2 * kMs);
  EXPECT_EQ(a.age(at(2 * kMs + 1)), 0);
  EXPECT_EQ(a.age(at(2 * kMs - 1)), 1);  // > max_age: not used
}

TEST(SlopeAge, RejectsANegativeHistory) { EXPECT_THROW(SlopeAge(-1), std::invalid_argument); }
