// SyncAnswers: the drive answers every SYNC with one TPDO1 and one TPDO2 (transmission type 1).
// Hand-written sequences of SYNCs sent and answers received, tick by tick, against what a tick
// should conclude: the newest answers are the last SYNC's, an earlier SYNC's, or none; a frame
// lost for good is forgiven after forgive_ticks ticks of answers that stay behind.
#include <gtest/gtest.h>

#include <stdexcept>

#include "daemon/core/sync_answers.hpp"

namespace antisway::core {
namespace {

using Ch = SyncAnswers::Channel;

void answer_both(SyncAnswers& a) {
  a.answer(Ch::kTpdo1);
  a.answer(Ch::kTpdo2);
}

TEST(SyncAnswers, EachSyncAnsweredBeforeTheNextTickIsCurrent) {
  SyncAnswers a(5);
  for (int tick = 0; tick < 20; ++tick) {
    a.sync_sent();
    answer_both(a);
    EXPECT_TRUE(a.current()) << tick;
    EXPECT_EQ(a.backlog(Ch::kTpdo1), 0u);
    EXPECT_EQ(a.backlog(Ch::kTpdo2), 0u);
  }
  EXPECT_EQ(a.forgiven(), 0u);
}

TEST(SyncAnswers, NoAnswerThisTickIsNotCurrent) {
  SyncAnswers a(5);
  a.sync_sent();
  answer_both(a);
  ASSERT_TRUE(a.current());
  a.sync_sent();  // its answers are late
  EXPECT_FALSE(a.current());
  EXPECT_EQ(a.backlog(Ch::kTpdo2), 1u);
}

// The case that made the loaded VM's cruise kick: the answers of SYNC 2 come only at the tick
// after SYNC 3 was sent, so that tick reads a pair that is one period old.
TEST(SyncAnswers, AnOlderSyncsAnswerIsNotCurrentAndTheCatchUpIs) {
  SyncAnswers a(5);
  a.sync_sent();  // SYNC 1
  answer_both(a);
  ASSERT_TRUE(a.current());
  a.sync_sent();  // SYNC 2: no answer by the next tick
  EXPECT_FALSE(a.current());
  EXPECT_FALSE(a.answered());
  a.sync_sent();   // SYNC 3
  answer_both(a);  // only SYNC 2's pair by the next tick
  EXPECT_FALSE(a.current());
  EXPECT_TRUE(a.answered());  // answers came, but not the last SYNC's
  EXPECT_EQ(a.backlog(Ch::kTpdo1), 1u);
  a.sync_sent();   // SYNC 4
  answer_both(a);  // SYNC 3's
  answer_both(a);  // and SYNC 4's: caught up
  EXPECT_TRUE(a.current());
  EXPECT_EQ(a.forgiven(), 0u);
}

TEST(SyncAnswers, BothTpdosAreNeeded) {
  SyncAnswers a(5);
  a.sync_sent();
  a.answer(Ch::kTpdo1);  // TPDO2 straddles the tick
  EXPECT_FALSE(a.current());
  EXPECT_EQ(a.backlog(Ch::kTpdo1), 0u);
  EXPECT_EQ(a.backlog(Ch::kTpdo2), 1u);
  a.sync_sent();
  a.answer(Ch::kTpdo2);  // the late one
  answer_both(a);        // and this SYNC's pair
  EXPECT_TRUE(a.current());
}

// One TPDO2 lost for good: every later pair arrives in time but the count stays one behind. The
// fifth tick of that (forgive_ticks = 5) counts from the present again and is current.
TEST(SyncAnswers, ALostFrameIsForgivenAfterForgiveTicks) {
  SyncAnswers a(5);
  a.sync_sent();
  answer_both(a);
  ASSERT_TRUE(a.current());
  a.sync_sent();
  a.answer(Ch::kTpdo1);  // its TPDO2 is lost
  EXPECT_FALSE(a.current());
  for (int tick = 1; tick <= 4; ++tick) {
    a.sync_sent();
    answer_both(a);
    EXPECT_FALSE(a.current()) << tick;
    EXPECT_EQ(a.backlog(Ch::kTpdo2), 1u);
  }
  a.sync_sent();
  answer_both(a);
  EXPECT_TRUE(a.current());
  EXPECT_EQ(a.forgiven(), 1u);
  EXPECT_EQ(a.backlog(Ch::kTpdo2), 0u);
  a.sync_sent();
  answer_both(a);
  EXPECT_TRUE(a.current());
  EXPECT_EQ(a.forgiven(), 1u);
}

// A silent drive (disconnected) is not forgiven, however long: nothing arrives to be believed.
// When it answers again, only the SYNCs after its return: forgiven after forgive_ticks.
TEST(SyncAnswers, ASilentDriveOnlyGrowsTheBacklog) {
  SyncAnswers a(3);
  a.sync_sent();
  answer_both(a);
  ASSERT_TRUE(a.current());
  for (int tick = 0; tick < 100; ++tick) {
    a.sync_sent();
    EXPECT_FALSE(a.current());
  }
  EXPECT_EQ(a.backlog(Ch::kTpdo1), 100u);
  EXPECT_EQ(a.forgiven(), 0u);
  a.sync_sent();
  answer_both(a);
  EXPECT_FALSE(a.current());
  a.sync_sent();
  answer_both(a);
  EXPECT_FALSE(a.current());
  a.sync_sent();
  answer_both(a);
  EXPECT_TRUE(a.current());  // the third tick of answers that stay behind
  EXPECT_EQ(a.forgiven(), 1u);
}

// Answers from before the count began (SYNCs sent by an earlier master) never make the count run
// ahead of the SYNCs sent: the next SYNC without an answer is still seen.
TEST(SyncAnswers, MoreAnswersThanSyncsDoNotRunAhead) {
  SyncAnswers a(5);
  answer_both(a);
  answer_both(a);
  a.sync_sent();
  answer_both(a);
  EXPECT_TRUE(a.current());
  a.sync_sent();
  EXPECT_FALSE(a.current());
}

TEST(SyncAnswers, ZeroForgiveTicksIsRefused) {
  EXPECT_THROW(SyncAnswers(0), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::core
