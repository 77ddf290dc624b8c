#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "drivers/can/inproc_bus.hpp"

namespace antisway::drivers {
namespace {

CanFrame make_frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

TEST(InprocBus, FrameReachesAllOtherEndpointsButNotTheSender) {
  InprocBus bus;
  auto a = bus.attach("a");
  auto b = bus.attach("b");
  auto c = bus.attach("c");
  ASSERT_EQ(a->send(make_frame(0x601, {0x2F, 0x60, 0x60, 0x00, 0x09, 0, 0, 0})), SendResult::kSent);

  CanFrame got;
  EXPECT_FALSE(a->receive(got));
  for (auto* e : {b.get(), c.get()}) {
    ASSERT_TRUE(e->receive(got));
    EXPECT_EQ(got.id, 0x601u);
    EXPECT_EQ(got.len, 8);
    EXPECT_EQ(got.data[0], 0x2F);
    EXPECT_EQ(got.data[4], 0x09);
    EXPECT_FALSE(e->receive(got));
  }
  EXPECT_EQ(a->counters().tx_frames, 1u);
  EXPECT_EQ(b->counters().rx_frames, 1u);
  EXPECT_EQ(bus.frames_on_bus(), 1u);
}

TEST(InprocBus, KeepsSendOrder) {
  InprocBus bus;
  auto a = bus.attach("a");
  auto b = bus.attach("b");
  for (std::uint32_t id = 0x100; id < 0x110; ++id) a->send(make_frame(id, {}));
  CanFrame got;
  for (std::uint32_t id = 0x100; id < 0x110; ++id) {
    ASSERT_TRUE(b->receive(got));
    EXPECT_EQ(got.id, id);
  }
  EXPECT_FALSE(b->receive(got));
}

TEST(InprocBus, FullQueueDropsAndCountsOverrun) {
  InprocBus bus;
  auto a = bus.attach("a");
  auto b = bus.attach("b", 3);
  for (std::uint32_t id = 1; id <= 5; ++id) a->send(make_frame(id, {}));
  EXPECT_EQ(b->counters().rx_overruns, 2u);
  CanFrame got;
  for (std::uint32_t id = 1; id <= 3; ++id) {
    ASSERT_TRUE(b->receive(got));
    EXPECT_EQ(got.id, id);  // the oldest are kept, the late ones dropped (as a socket does)
  }
  EXPECT_FALSE(b->receive(got));
  // The ring keeps working after wrapping around.
  a->send(make_frame(7, {}));
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.id, 7u);
}

TEST(InprocBus, FiltersSelectByIdAndMask) {
  InprocBus bus;
  auto a = bus.attach("a");
  auto b = bus.attach("b");
  // Everything from node 5 (low 7 bits = 5) and the exact SYNC id.
  const CanFilter filters[] = {{0x005, 0x07F, false, true}, CanFilter::exact(0x080)};
  b->set_filters(filters);
  a->send(make_frame(0x185, {}));
  a->send(make_frame(0x186, {}));
  a->send(make_frame(0x080, {}));
  a->send(make_frame(0x705, {0x05}));
  CanFrame ext = make_frame(0x185, {});
  ext.extended = true;
  a->send(ext);  // 29-bit frame does not match an 11-bit filter
  std::vector<std::uint32_t> ids;
  CanFrame got;
  while (b->receive(got)) ids.push_back(got.id);
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x185, 0x080, 0x705}));
}

TEST(InprocBus, ObserverSeesEveryFrameWithSenderName) {
  InprocBus bus;
  std::vector<std::pair<std::uint32_t, std::string>> seen;
  bus.set_observer(
      [&](const CanFrame& f, const std::string& who) { seen.emplace_back(f.id, who); });
  auto a = bus.attach("master");
  auto b = bus.attach("drive");
  a->send(make_frame(0x000, {0x01, 0x00}));
  b->send(make_frame(0x701, {0x05}));
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0], (std::pair<std::uint32_t, std::string>{0x000, "master"}));
  EXPECT_EQ(seen[1], (std::pair<std::uint32_t, std::string>{0x701, "drive"}));
}

TEST(InprocBus, ObserverMayAnswerFromInsideTheHook) {
  InprocBus bus;
  auto master = bus.attach("master");
  auto device = bus.attach("device");
  bus.set_observer([&](const CanFrame& f, const std::string& who) {
    if (who == "master" && f.id == 0x601) device->send(make_frame(0x581, {0x60}));
  });
  master->send(make_frame(0x601, {0x40}));
  CanFrame got;
  ASSERT_TRUE(master->receive(got));
  EXPECT_EQ(got.id, 0x581u);
}

TEST(InprocBus, ClockStampsReceivedFrames) {
  InprocBus bus;
  std::uint64_t now = 1000;
  bus.set_clock([&] { return now; });
  auto a = bus.attach("a");
  auto b = bus.attach("b");
  a->send(make_frame(1, {}));
  now = 2500;
  a->send(make_frame(2, {}));
  CanFrame got;
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.timestamp_ns, 1000u);
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.timestamp_ns, 2500u);
}

TEST(InprocBus, InjectedQueueFullIsCountedAndNotDelivered) {
  InprocBus bus;
  auto a = bus.attach("a");
  auto b = bus.attach("b");
  a->inject_send_result(SendResult::kQueueFull);
  EXPECT_EQ(a->send(make_frame(1, {})), SendResult::kQueueFull);
  EXPECT_EQ(a->counters().tx_queue_full, 1u);
  CanFrame got;
  EXPECT_FALSE(b->receive(got));
  a->inject_send_result(std::nullopt);
  EXPECT_EQ(a->send(make_frame(1, {})), SendResult::kSent);
  a->inject_state(BusState::kBusOff);
  EXPECT_EQ(a->state(), BusState::kBusOff);
  EXPECT_EQ(a->send(make_frame(1, {})), SendResult::kBusOff);
}

TEST(InprocBus, RejectsOverlongFrameAndZeroCapacity) {
  InprocBus bus;
  auto a = bus.attach("a");
  CanFrame f;
  f.len = 9;
  EXPECT_EQ(a->send(f), SendResult::kError);
  EXPECT_THROW(bus.attach("x", 0), std::invalid_argument);
}

TEST(InprocBus, EndpointOutlivingHubReportsDown) {
  std::unique_ptr<InprocBus::Endpoint> a;
  {
    InprocBus bus;
    a = bus.attach("a");
  }
  EXPECT_EQ(a->state(), BusState::kDown);
  EXPECT_EQ(a->send(make_frame(1, {})), SendResult::kError);
}

TEST(InprocBus, ConcurrentSendersLoseNothing) {
  InprocBus bus;
  auto rx = bus.attach("rx", 4096);
  auto t1 = bus.attach("t1");
  auto t2 = bus.attach("t2");
  auto run = [](InprocBus::Endpoint* e, std::uint32_t id) {
    for (int i = 0; i < 1000; ++i) e->send(make_frame(id, {static_cast<std::uint8_t>(i & 0xFF)}));
  };
  std::thread a(run, t1.get(), 0x101), b(run, t2.get(), 0x102);
  a.join();
  b.join();
  int n101 = 0, n102 = 0;
  std::uint8_t expect101 = 0, expect102 = 0;
  CanFrame got;
  while (rx->receive(got)) {
    // Each sender's frames arrive in its own order.
    if (got.id == 0x101) {
      EXPECT_EQ(got.data[0], expect101++);
      ++n101;
    }
    if (got.id == 0x102) {
      EXPECT_EQ(got.data[0], expect102++);
      ++n102;
    }
  }
  EXPECT_EQ(n101, 1000);
  EXPECT_EQ(n102, 1000);
}

TEST(InprocBus, RecoverCountsAttemptsAndRestoresErrorActiveOnlyWhenSetToSucceed) {
  InprocBus bus;
  auto a = bus.attach("a");
  auto b = bus.attach("b");
  a->inject_state(BusState::kBusOff);
  RecoveryResult r = a->recover();
  EXPECT_TRUE(r.requested);
  EXPECT_STREQ(r.detail, "in-process bus: recovery requested, bus unchanged");
  EXPECT_EQ(a->state(), BusState::kBusOff);
  EXPECT_EQ(a->send(make_frame(1, {})), SendResult::kBusOff);

  a->set_recovery_refusal("refused for the test");
  r = a->recover();
  EXPECT_FALSE(r.requested);
  EXPECT_STREQ(r.detail, "refused for the test");
  EXPECT_EQ(a->state(), BusState::kBusOff);

  a->set_recovery_refusal(nullptr);
  a->set_recovery_succeeds(true);
  r = a->recover();
  EXPECT_TRUE(r.requested);
  EXPECT_STREQ(r.detail, "in-process bus: recovered");
  EXPECT_EQ(a->state(), BusState::kErrorActive);
  EXPECT_EQ(a->recovery_attempts(), 3u);
  EXPECT_EQ(a->send(make_frame(2, {})), SendResult::kSent);
  CanFrame got;
  ASSERT_TRUE(b->receive(got));
  EXPECT_EQ(got.id, 2u);
  EXPECT_EQ(b->recovery_attempts(), 0u);  // per endpoint
}

TEST(InprocBus, BaseClassRecoverIsNotSupported) {
  struct Minimal final : CanBus {
    SendResult send(const CanFrame&) override { return SendResult::kSent; }
    bool receive(CanFrame&) override { return false; }
    BusState state() const override { return BusState::kBusOff; }
    BusCounters counters() const override { return {}; }
  } minimal;
  const RecoveryResult r = minimal.recover();
  EXPECT_FALSE(r.requested);
  EXPECT_STREQ(r.detail, "recovery not supported");
}

}  // namespace
}  // namespace antisway::drivers
