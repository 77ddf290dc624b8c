// SyncPdoAge: a synchronous PDO is stale only when it is both older than the timeout and more
// than timeout / period SYNCs went out since it came (hand-counted SYNC sequences below).
#include <gtest/gtest.h>

#include <cstdint>

#include "drivers/canopen/sync_pdo_age.hpp"

using antisway::drivers::canopen::SyncPdoAge;

namespace {
constexpr std::uint64_t kMs = 1'000'000;
}

TEST(SyncPdoAge, AtASteadySyncRateItFlipsWithTheTimeout) {
  // 20 ms timeout, 1 ms SYNCs: 20 SYNCs may go unanswered, the 21st makes it stale.
  SyncPdoAge age(20 * kMs, 1 * kMs);
  EXPECT_EQ(age.stale_after_syncs(), 20u);
  EXPECT_FALSE(age.stale(0));  // no value yet: not "stale", no data
  age.arrived(0);
  for (int k = 1; k <= 20; ++k) {
    age.sync_sent();
    EXPECT_FALSE(age.stale(static_cast<std::uint64_t>(k) * kMs)) << k;
  }
  age.sync_sent();                    // the 21st SYNC without an answer
  EXPECT_FALSE(age.stale(20 * kMs));  // not older than 20 ms yet: both rules must hold
  EXPECT_TRUE(age.stale(20 * kMs + 1));
  EXPECT_EQ(age.syncs_since_value(), 21u);
  age.arrived(21 * kMs);
  EXPECT_FALSE(age.stale(21 * kMs));
  EXPECT_EQ(age.syncs_since_value(), 0u);
}

TEST(SyncPdoAge, AStalledMasterThatSentNoSyncDoesNotMakeTheValueStale) {
  // The loop answers SYNC 1 at 1 ms, then stalls 30 ms without sending SYNC: the device had
  // nothing to answer. Then SYNCs resume without an answer: stale only after 21 of them.
  SyncPdoAge age(20 * kMs, 1 * kMs);
  age.sync_sent();
  age.arrived(1 * kMs);
  EXPECT_FALSE(age.stale(31 * kMs));
  for (int k = 1; k <= 20; ++k) age.sync_sent();
  EXPECT_FALSE(age.stale(51 * kMs));
  age.sync_sent();
  EXPECT_TRUE(age.stale(52 * kMs));
}

TEST(SyncPdoAge, WithoutASyncPeriodTheWallTimeAloneCounts) {
  SyncPdoAge age(100, 0);
  age.arrived(1000);
  EXPECT_FALSE(age.stale(1100));
  EXPECT_TRUE(age.stale(1101));  // no SYNC ever sent, stale all the same
  EXPECT_FALSE(age.stale(900));  // stamped after now (clock skew): fresh
}

TEST(SyncPdoAge, ATimeoutShorterThanAPeriodStillNeedsOneMissedSync) {
  SyncPdoAge age(5 * kMs, 10 * kMs);
  EXPECT_EQ(age.stale_after_syncs(), 1u);
  age.arrived(0);
  age.sync_sent();
  EXPECT_FALSE(age.stale(6 * kMs));
  age.sync_sent();
  EXPECT_TRUE(age.stale(20 * kMs));
}

TEST(SyncPdoAge, ZeroTimeoutIsNeverStale) {
  SyncPdoAge age(0, 1 * kMs);
  age.arrived(0);
  for (int k = 0; k < 1000; ++k) age.sync_sent();
  EXPECT_FALSE(age.stale(10'000 * kMs));
}
