// Heartbeat producer/consumer against CiA 301 7.2.8.3.2 (0x700 + node, one state byte).
#include <gtest/gtest.h>

#include "drivers/canopen/heartbeat.hpp"

namespace antisway::drivers::canopen {
namespace {

constexpr std::uint64_t kMs = 1'000'000;

CanFrame hb(std::uint32_t id, std::uint8_t state) {
  CanFrame f;
  f.id = id;
  f.len = 1;
  f.data[0] = state;
  return f;
}

TEST(HeartbeatProducer, FrameAndPeriod) {
  const CanFrame f = heartbeat_frame(5, NmtState::kOperational);
  EXPECT_EQ(f.id, 0x705u);
  EXPECT_EQ(f.len, 1);
  EXPECT_EQ(f.data[0], 0x05);
  EXPECT_EQ(heartbeat_frame(5, NmtState::kPreOperational).data[0], 0x7F);

  HeartbeatProducer p(1, 100 * kMs);
  EXPECT_TRUE(p.poll(0, NmtState::kOperational));
  EXPECT_FALSE(p.poll(99 * kMs, NmtState::kOperational));
  EXPECT_TRUE(p.poll(101 * kMs, NmtState::kOperational));
  EXPECT_FALSE(p.poll(199 * kMs, NmtState::kOperational));  // on the 0,100,200 grid
  EXPECT_TRUE(p.poll(200 * kMs, NmtState::kOperational));
  EXPECT_THROW(HeartbeatProducer(0, kMs), std::invalid_argument);
}

TEST(HeartbeatConsumer, TimeoutOnlyAfterFirstHeartbeatByDefault) {
  HeartbeatConsumer c;
  c.watch(1, 100 * kMs);
  HeartbeatEvent ev[4];
  EXPECT_EQ(c.check_timeouts(10'000 * kMs, ev), 0u);  // never seen, not armed
  auto e = c.on_frame(hb(0x701, 0x05), 20'000 * kMs);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kStateChanged);
  EXPECT_EQ(e->state, NmtState::kOperational);
  EXPECT_EQ(c.check_timeouts(20'100 * kMs, ev), 0u);  // exactly at the limit: not late
  ASSERT_EQ(c.check_timeouts(20'101 * kMs, ev), 1u);
  EXPECT_EQ(ev[0].kind, HeartbeatEventKind::kTimeout);
  EXPECT_EQ(ev[0].node, 1);
  EXPECT_EQ(ev[0].time_ns, 20'100 * kMs);
  EXPECT_EQ(c.check_timeouts(30'000 * kMs, ev), 0u);  // reported once per silence
  EXPECT_TRUE(c.status(1).timed_out);
  e = c.on_frame(hb(0x701, 0x05), 30'001 * kMs);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kRecovered);
  EXPECT_FALSE(c.status(1).timed_out);
  EXPECT_EQ(c.timeouts(), 1u);
}

TEST(HeartbeatConsumer, ArmedNodeThatNeverAppearsTimesOut) {
  HeartbeatConsumer c;
  c.watch(2, 50 * kMs, 1000 * kMs);
  HeartbeatEvent ev[2];
  EXPECT_EQ(c.check_timeouts(1050 * kMs, ev), 0u);
  ASSERT_EQ(c.check_timeouts(1051 * kMs, ev), 1u);
  EXPECT_EQ(ev[0].node, 2);
  EXPECT_FALSE(c.status(2).seen);
}

TEST(HeartbeatConsumer, PerNodeTimeouts) {
  HeartbeatConsumer c;
  c.watch(1, 100 * kMs);
  c.watch(2, 300 * kMs);
  c.watch(3, 1000 * kMs);
  c.on_frame(hb(0x701, 0x05), 0);
  c.on_frame(hb(0x702, 0x05), 0);
  c.on_frame(hb(0x703, 0x7F), 0);
  HeartbeatEvent ev[4];
  ASSERT_EQ(c.check_timeouts(200 * kMs, ev), 1u);
  EXPECT_EQ(ev[0].node, 1);
  ASSERT_EQ(c.check_timeouts(400 * kMs, ev), 1u);
  EXPECT_EQ(ev[0].node, 2);
  c.on_frame(hb(0x703, 0x7F), 900 * kMs);  // node 3 keeps going
  EXPECT_EQ(c.check_timeouts(1500 * kMs, ev), 0u);
}

TEST(HeartbeatConsumer, EventsThatDoNotFitComeNextCall) {
  HeartbeatConsumer c;
  for (NodeId n = 1; n <= 3; ++n) c.watch(n, 10 * kMs, 0);
  HeartbeatEvent ev[2];
  EXPECT_EQ(c.check_timeouts(11 * kMs, ev), 2u);
  ASSERT_EQ(c.check_timeouts(11 * kMs, ev), 1u);
  EXPECT_EQ(ev[0].node, 3);
}

TEST(HeartbeatConsumer, BootUpStateChangeAndTimestamps) {
  HeartbeatConsumer c;
  c.watch(1, 100 * kMs);
  auto e = c.on_frame(hb(0x701, 0x00), 5 * kMs);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kBootUp);
  e = c.on_frame(hb(0x701, 0x7F), 6 * kMs);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kStateChanged);
  EXPECT_EQ(e->state, NmtState::kPreOperational);
  EXPECT_FALSE(c.on_frame(hb(0x701, 0x7F), 7 * kMs));  // same state, no event
  CanFrame stamped = hb(0x701, 0x05);
  stamped.timestamp_ns = 42;
  e = c.on_frame(stamped, 8 * kMs);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->time_ns, 42u);  // the kernel time stamp wins
  EXPECT_EQ(c.status(1).last_heartbeat_ns, 42u);
  // A boot-up after a reset is reported even though the node was operational.
  e = c.on_frame(hb(0x701, 0x00), 9 * kMs);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kBootUp);
}

TEST(HeartbeatConsumer, MalformedFramesCountedNotFatal) {
  HeartbeatConsumer c;
  c.watch(1, 100 * kMs);
  CanFrame two = hb(0x701, 0x05);
  two.len = 2;
  auto e = c.on_frame(two, 0);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kMalformed);
  EXPECT_STRNE(e->reason, "");
  e = c.on_frame(hb(0x701, 0x03), 0);  // not an NMT state
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kMalformed);
  e = c.on_frame(hb(0x701, 0x85), 0);  // bit 7 is reserved in a heartbeat
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, HeartbeatEventKind::kMalformed);
  EXPECT_EQ(c.malformed_frames(), 3u);
  EXPECT_FALSE(c.status(1).seen);                // malformed frames do not count as a heartbeat
  EXPECT_FALSE(c.on_frame(hb(0x702, 0x05), 0));  // unwatched node: ignored
  EXPECT_FALSE(c.on_frame(hb(0x181, 0x05), 0));  // not a heartbeat id
  EXPECT_THROW(c.watch(0, kMs), std::invalid_argument);
  EXPECT_THROW(c.watch(1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::drivers::canopen
