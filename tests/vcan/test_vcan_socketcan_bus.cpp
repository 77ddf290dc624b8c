// SocketCanBus on a real vcan interface: kernel receive time stamps and a transmit burst into a
// one-frame transmit queue.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "drivers/can/socketcan_bus.hpp"
#include "tests/vcan/vcan_harness.hpp"

namespace antisway {
namespace {

using namespace vcan_test;
using drivers::CanFrame;
using drivers::SendResult;

CanFrame frame(std::uint32_t id, std::uint32_t counter) {
  CanFrame f;
  f.id = id;
  f.len = 4;
  for (int i = 0; i < 4; ++i) f.data[i] = static_cast<std::uint8_t>(counter >> (8 * i));
  return f;
}

TEST(VcanSocketCanBus, KernelReceiveTimestampsAreNonZeroAndMonotonic) {
  drivers::SocketCanBus tx(interface_name());
  drivers::SocketCanBus rx(interface_name());
  const drivers::CanFilter only = drivers::CanFilter::exact(0x321);
  rx.set_filters({&only, 1});
  const std::uint64_t before = realtime_ns();
  constexpr std::uint32_t kFrames = 200;
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    ASSERT_EQ(tx.send(frame(0x321, i)), SendResult::kSent);
    if (i % 20 == 0) sleep_ms(2);  // spread them over some milliseconds
  }
  std::vector<CanFrame> got;
  ASSERT_TRUE(wait_until([&] { return got.size() == kFrames; }, 5000,
                         [&] {
                           CanFrame f;
                           while (rx.receive(f)) got.push_back(f);
                         }));
  const std::uint64_t after = realtime_ns();
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    const CanFrame& f = got[i];
    ASSERT_EQ(f.data[0] | f.data[1] << 8, static_cast<int>(i)) << "order";
    ASSERT_NE(f.timestamp_ns, 0u) << "frame " << i;
    // SO_TIMESTAMPNS is CLOCK_REALTIME: inside the burst's wall-clock interval.
    ASSERT_GE(f.timestamp_ns, before) << "frame " << i;
    ASSERT_LE(f.timestamp_ns, after) << "frame " << i;
    if (i > 0) {
      ASSERT_GE(f.timestamp_ns, got[i - 1].timestamp_ns) << "frame " << i;
    }
  }
  EXPECT_GT(got.back().timestamp_ns, got.front().timestamp_ns);  // the sleeps in between
  EXPECT_EQ(rx.counters().rx_frames, kFrames);
  EXPECT_EQ(tx.counters().tx_frames, kFrames);
}

// With txqueuelen 1 a burst of sends without a reader: every send returns at once with kSent or
// kQueueFull, and the counters agree with the results. vcan hands each frame straight back to
// the receive path, so its queue may never fill: the numbers are printed for the report.
TEST(VcanSocketCanBus, BurstIntoOneFrameTransmitQueueNeverBlocks) {
  const std::string iface = interface_name();
  const std::string txq_path = "/sys/class/net/" + iface + "/tx_queue_len";
  const std::string old_len = read_file(txq_path);
  if (run({"ip", "link", "set", iface, "txqueuelen", "1"}) != 0) {
    GTEST_SKIP() << "cannot set txqueuelen (not root?)";
  }
  drivers::SocketCanBus tx(iface);
  drivers::SocketCanBus rx(iface);  // never read: its receive buffer overflows
  constexpr std::uint32_t kFrames = 200'000;
  std::uint64_t sent = 0, full = 0, other = 0;
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    switch (tx.send(frame(0x322, i))) {
      case SendResult::kSent:
        ++sent;
        break;
      case SendResult::kQueueFull:
        ++full;
        break;
      default:
        ++other;
        break;
    }
  }
  run({"ip", "link", "set", iface, "txqueuelen",
       old_len.empty() ? "1000" : old_len.substr(0, old_len.find('\n'))});
  std::printf("burst of %u frames into txqueuelen 1: %llu sent, %llu kQueueFull, %llu other\n",
              kFrames, static_cast<unsigned long long>(sent), static_cast<unsigned long long>(full),
              static_cast<unsigned long long>(other));
  RecordProperty("queue_full", std::to_string(full));
  EXPECT_EQ(other, 0u) << "errno " << tx.last_errno();
  EXPECT_EQ(sent + full, kFrames);
  EXPECT_EQ(tx.counters().tx_frames, sent);
  EXPECT_EQ(tx.counters().tx_queue_full, full);
}

}  // namespace
}  // namespace antisway
