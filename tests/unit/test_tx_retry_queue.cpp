// TxRetryQueue over the in-process bus (whose endpoint can play a full transmit queue) and over
// a scripted bus for partial flushes: frames reach the bus in the order they were sent, the
// newest is the one dropped on overflow, and only kQueueFull is retried.
#include <gtest/gtest.h>

#include <cstdint>
#include <deque>
#include <stdexcept>
#include <vector>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/can/tx_retry_queue.hpp"

namespace antisway::drivers {
namespace {

CanFrame frame(std::uint32_t id) {
  CanFrame f;
  f.id = id;
  f.len = 1;
  f.data[0] = static_cast<std::uint8_t>(id);
  return f;
}

std::vector<std::uint32_t> drain_ids(CanBus& rx) {
  std::vector<std::uint32_t> ids;
  CanFrame f;
  while (rx.receive(f)) ids.push_back(f.id);
  return ids;
}

using Ids = std::vector<std::uint32_t>;

// Returns scripted results (kSent once the script is used up) and records what it accepted.
class ScriptedBus final : public CanBus {
 public:
  std::deque<SendResult> script;
  Ids accepted;
  int calls = 0;

  SendResult send(const CanFrame& f) override {
    ++calls;
    SendResult r = SendResult::kSent;
    if (!script.empty()) {
      r = script.front();
      script.pop_front();
    }
    if (r == SendResult::kSent) accepted.push_back(f.id);
    return r;
  }
  bool receive(CanFrame&) override { return false; }
  BusState state() const override { return BusState::kErrorActive; }
  BusCounters counters() const override { return {}; }
};

class TxRetryQueueTest : public ::testing::Test {
 protected:
  InprocBus hub;
  std::unique_ptr<InprocBus::Endpoint> tx = hub.attach("master");
  std::unique_ptr<InprocBus::Endpoint> rx = hub.attach("drive");
};

TEST_F(TxRetryQueueTest, SendsStraightThroughWhileNothingWaits) {
  TxRetryQueue q;
  EXPECT_EQ(q.send(*tx, frame(0x201)), SendResult::kSent);
  EXPECT_EQ(q.send(*tx, frame(0x080)), SendResult::kSent);
  EXPECT_EQ(q.pending(), 0u);
  EXPECT_EQ(drain_ids(*rx), (Ids{0x201, 0x080}));
  const TxRetryCounters c = q.counters();
  EXPECT_EQ(c.queued, 0u);
  EXPECT_EQ(c.retried_ok, 0u);
  EXPECT_EQ(c.dropped, 0u);
  EXPECT_EQ(c.other_errors, 0u);
  EXPECT_EQ(q.flush(*tx), 0u);
}

TEST_F(TxRetryQueueTest, FramesAfterAFullQueueComeOutNextTickInTheOriginalOrder) {
  TxRetryQueue q;
  // Tick 1: RPDO goes out, then the queue is full for SYNC; the TPDO of the same cycle must not
  // overtake SYNC even though the bus has room again.
  EXPECT_EQ(q.send(*tx, frame(0x201)), SendResult::kSent);
  tx->inject_send_result(SendResult::kQueueFull);
  EXPECT_EQ(q.send(*tx, frame(0x080)), SendResult::kQueueFull);
  tx->inject_send_result(std::nullopt);
  EXPECT_EQ(q.send(*tx, frame(0x301)), SendResult::kQueueFull);  // waits behind 0x080
  EXPECT_EQ(q.pending(), 2u);
  EXPECT_EQ(drain_ids(*rx), (Ids{0x201}));
  EXPECT_EQ(tx->counters().tx_queue_full, 1u);  // the bus was tried once only

  // Tick 2: flush first, then the new cycle's frames.
  EXPECT_EQ(q.flush(*tx), 2u);
  EXPECT_EQ(q.pending(), 0u);
  EXPECT_EQ(q.send(*tx, frame(0x202)), SendResult::kSent);
  EXPECT_EQ(drain_ids(*rx), (Ids{0x080, 0x301, 0x202}));
  const TxRetryCounters c = q.counters();
  EXPECT_EQ(c.queued, 2u);
  EXPECT_EQ(c.retried_ok, 2u);
  EXPECT_EQ(c.dropped, 0u);
  EXPECT_EQ(c.other_errors, 0u);
}

TEST_F(TxRetryQueueTest, FlushThatMeetsAFullQueueAgainKeepsEverythingInOrder) {
  TxRetryQueue q;
  tx->inject_send_result(SendResult::kQueueFull);
  for (std::uint32_t id = 1; id <= 3; ++id)
    EXPECT_EQ(q.send(*tx, frame(id)), SendResult::kQueueFull);
  EXPECT_EQ(q.flush(*tx), 0u);  // still full: nothing lost, nothing reordered
  EXPECT_EQ(q.pending(), 3u);
  EXPECT_EQ(q.send(*tx, frame(4)), SendResult::kQueueFull);
  tx->inject_send_result(std::nullopt);
  EXPECT_EQ(q.flush(*tx), 4u);
  EXPECT_EQ(drain_ids(*rx), (Ids{1, 2, 3, 4}));
  EXPECT_EQ(q.counters().queued, 4u);
  EXPECT_EQ(q.counters().retried_ok, 4u);
}

TEST(TxRetryQueue, FlushStopsAtTheFirstFrameThatFailsAgain) {
  ScriptedBus bus;
  TxRetryQueue q;
  bus.script = {SendResult::kQueueFull};
  EXPECT_EQ(q.send(bus, frame(1)), SendResult::kQueueFull);
  EXPECT_EQ(q.send(bus, frame(2)), SendResult::kQueueFull);
  EXPECT_EQ(q.send(bus, frame(3)), SendResult::kQueueFull);
  EXPECT_EQ(bus.calls, 1);  // 2 and 3 were not offered to the bus at all

  bus.script = {SendResult::kSent, SendResult::kQueueFull};
  EXPECT_EQ(q.flush(bus), 1u);  // 1 out, 2 full again: stop, 3 not tried
  EXPECT_EQ(bus.calls, 3);
  EXPECT_EQ(q.pending(), 2u);
  EXPECT_EQ(q.flush(bus), 2u);
  EXPECT_EQ(bus.accepted, (Ids{1, 2, 3}));
  EXPECT_EQ(q.counters().retried_ok, 3u);
}

TEST_F(TxRetryQueueTest, OverflowDropsTheNewestFrameAndKeepsTheOldestInOrder) {
  TxRetryQueue q(3);
  tx->inject_send_result(SendResult::kQueueFull);
  for (std::uint32_t id = 1; id <= 5; ++id)
    EXPECT_EQ(q.send(*tx, frame(id)), SendResult::kQueueFull);
  EXPECT_EQ(q.pending(), 3u);
  EXPECT_EQ(q.counters().queued, 3u);
  EXPECT_EQ(q.counters().dropped, 2u);  // frames 4 and 5
  tx->inject_send_result(std::nullopt);
  EXPECT_EQ(q.flush(*tx), 3u);
  EXPECT_EQ(drain_ids(*rx), (Ids{1, 2, 3}));
  // Room again: the ring wrapped around without disturbing the order.
  tx->inject_send_result(SendResult::kQueueFull);
  for (std::uint32_t id = 6; id <= 8; ++id) q.send(*tx, frame(id));
  tx->inject_send_result(std::nullopt);
  EXPECT_EQ(q.flush(*tx), 3u);
  EXPECT_EQ(drain_ids(*rx), (Ids{6, 7, 8}));
  EXPECT_EQ(q.counters().dropped, 2u);
}

TEST_F(TxRetryQueueTest, BusOffAndErrorAreReturnedAndCountedNotQueued) {
  TxRetryQueue q;
  tx->inject_state(BusState::kBusOff);
  EXPECT_EQ(q.send(*tx, frame(1)), SendResult::kBusOff);
  tx->inject_state(BusState::kDown);
  EXPECT_EQ(q.send(*tx, frame(2)), SendResult::kError);
  EXPECT_EQ(q.pending(), 0u);
  EXPECT_EQ(q.counters().other_errors, 2u);
  EXPECT_EQ(q.counters().queued, 0u);
  tx->inject_state(BusState::kErrorActive);
  EXPECT_EQ(q.send(*tx, frame(3)), SendResult::kSent);
  EXPECT_EQ(drain_ids(*rx), (Ids{3}));
}

TEST(TxRetryQueue, HardErrorDuringFlushRemovesThatFrameAndStops) {
  ScriptedBus bus;
  TxRetryQueue q;
  bus.script = {SendResult::kQueueFull};
  for (std::uint32_t id = 1; id <= 3; ++id) q.send(bus, frame(id));
  bus.script = {SendResult::kBusOff};
  EXPECT_EQ(q.flush(bus), 0u);
  EXPECT_EQ(q.pending(), 2u);  // frame 1 is gone, 2 and 3 wait
  EXPECT_EQ(q.counters().other_errors, 1u);
  EXPECT_EQ(q.flush(bus), 2u);
  EXPECT_EQ(bus.accepted, (Ids{2, 3}));
}

TEST(TxRetryQueue, ClearDiscardsWaitingFrames) {
  ScriptedBus bus;
  TxRetryQueue q(4);
  bus.script = {SendResult::kQueueFull};
  for (std::uint32_t id = 1; id <= 3; ++id) q.send(bus, frame(id));
  EXPECT_EQ(q.clear(), 3u);
  EXPECT_EQ(q.pending(), 0u);
  EXPECT_EQ(q.counters().discarded, 3u);
  EXPECT_EQ(q.send(bus, frame(9)), SendResult::kSent);  // nothing waits: straight out
  EXPECT_EQ(bus.accepted, (Ids{9}));
}

TEST(TxRetryQueue, RejectsZeroCapacity) {
  EXPECT_THROW(TxRetryQueue(0), std::invalid_argument);
  EXPECT_EQ(TxRetryQueue().capacity(), 32u);
}

TEST_F(TxRetryQueueTest, SendAndFlushDoNotAllocate) {
  ASSERT_NE(rt::alloc_counter::coverage(), rt::alloc_counter::Coverage::kNone);
  TxRetryQueue q(8);
  const rt::alloc_counter::Scope allocations;
  for (int tick = 0; tick < 50; ++tick) {
    q.flush(*tx);
    tx->inject_send_result(tick % 3 == 0 ? std::optional<SendResult>(SendResult::kQueueFull)
                                         : std::nullopt);
    for (std::uint32_t id = 1; id <= 4; ++id) q.send(*tx, frame(id));
    tx->inject_send_result(std::nullopt);
    CanFrame f;
    while (rx->receive(f)) {
    }
  }
  EXPECT_EQ(allocations.allocations(), 0u)
      << "coverage: " << rt::alloc_counter::coverage_name(rt::alloc_counter::coverage());
  EXPECT_GT(q.counters().retried_ok, 0u);  // the loop did exercise the retry path
}

}  // namespace
}  // namespace antisway::drivers
