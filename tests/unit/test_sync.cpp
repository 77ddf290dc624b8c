// SYNC producer against CiA 301 7.2.5 (COB-ID 0x80; counter 1..overflow value of 0x1019).
#include <gtest/gtest.h>

#include "drivers/canopen/sync.hpp"

namespace antisway::drivers::canopen {
namespace {

TEST(Sync, WithoutCounterIsEmptyFrame) {
  SyncProducer sync;
  for (int i = 0; i < 3; ++i) {
    const CanFrame f = sync.next_frame();
    EXPECT_EQ(f.id, 0x080u);
    EXPECT_EQ(f.len, 0);
    EXPECT_TRUE(is_sync_frame(f));
    EXPECT_FALSE(sync_counter(f));
  }
}

TEST(Sync, CounterRunsFromOneToOverflowAndWraps) {
  SyncProducer sync(3);
  std::vector<int> seen;
  for (int i = 0; i < 7; ++i) {
    const CanFrame f = sync.next_frame();
    EXPECT_EQ(f.id, 0x080u);
    EXPECT_EQ(f.len, 1);
    seen.push_back(f.data[0]);
  }
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 3, 1, 2, 3, 1}));
  sync.reset_counter();
  EXPECT_EQ(sync_counter(sync.next_frame()), 1);
}

TEST(Sync, CounterOf240) {
  SyncProducer sync(240);
  CanFrame f;
  for (int i = 0; i < 240; ++i) f = sync.next_frame();
  EXPECT_EQ(f.data[0], 240);
  EXPECT_EQ(sync.next_frame().data[0], 1);
}

TEST(Sync, ReservedOverflowValuesRejected) {
  EXPECT_THROW(SyncProducer(1), std::invalid_argument);
  EXPECT_THROW(SyncProducer(241), std::invalid_argument);
  EXPECT_NO_THROW(SyncProducer(2));
}

TEST(Sync, RecognisesOnlySyncFrames) {
  CanFrame f;
  f.id = 0x081;  // EMCY of node 1
  EXPECT_FALSE(is_sync_frame(f));
  f.id = 0x080;
  f.len = 2;
  EXPECT_FALSE(is_sync_frame(f));
}

}  // namespace
}  // namespace antisway::drivers::canopen
