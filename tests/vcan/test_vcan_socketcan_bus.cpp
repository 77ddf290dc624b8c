// SocketCanBus on a real vcan interface: kernel receive time stamps, a transmit burst into a
// one-frame transmit queue, error frames injected from user space (cansend), recover() against
// the kernel, and the interface going down and up again.

#include <gtest/gtest.h>
#include <time.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "drivers/can/socketcan_bus.hpp"
#include "tests/vcan/vcan_harness.hpp"

namespace antisway {
namespace {

using namespace vcan_test;
using drivers::BusState;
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
  const std::uint64_t before = monotonic_ns();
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
  const std::uint64_t after = monotonic_ns();
  for (std::uint32_t i = 0; i < kFrames; ++i) {
    const CanFrame& f = got[i];
    ASSERT_EQ(f.data[0] | f.data[1] << 8, static_cast<int>(i)) << "order";
    ASSERT_NE(f.timestamp_ns, 0u) << "frame " << i;
    // SO_TIMESTAMPNS converted to CLOCK_MONOTONIC: inside the burst's interval on that clock.
    ASSERT_GE(f.timestamp_ns, before) << "frame " << i;
    ASSERT_LE(f.timestamp_ns, after) << "frame " << i;
    if (i > 0) {
      ASSERT_GE(f.timestamp_ns, got[i - 1].timestamp_ns) << "frame " << i;
    }
  }
  EXPECT_GT(got.back().timestamp_ns, got.front().timestamp_ns);  // the sleeps in between
  EXPECT_EQ(rx.counters().rx_frames, kFrames);
  EXPECT_EQ(tx.counters().tx_frames, kFrames);
  EXPECT_EQ(rx.rx_clock().steps(), 0u);
}

// A frame the kernel received long before the loop drains it is judged by the kernel's time: sent,
// left 200 ms in the socket, drained; its stamp lies between the reads of the monotonic clock
// around the send, so its age at the drain is the real one (at least the 200 ms slept), where a
// drain-time stamp would have made it 0.
TEST(VcanSocketCanBus, FrameDrainedLateCarriesTheKernelReceiveTime) {
  drivers::SocketCanBus tx(interface_name());
  drivers::SocketCanBus rx(interface_name());
  const drivers::CanFilter only = drivers::CanFilter::exact(0x322);
  rx.set_filters({&only, 1});
  CanFrame f;
  while (rx.receive(f)) {
  }
  const std::uint64_t before_send = monotonic_ns();
  ASSERT_EQ(tx.send(frame(0x322, 7)), SendResult::kSent);
  const std::uint64_t after_send = monotonic_ns();
  sleep_ms(200);
  const std::uint64_t drain = monotonic_ns();
  ASSERT_TRUE(rx.receive(f));
  EXPECT_EQ(f.id, 0x322u);
  EXPECT_GE(f.timestamp_ns, before_send);
  EXPECT_LE(f.timestamp_ns, after_send);
  EXPECT_GE(drain - f.timestamp_ns, 200'000'000u) << "the age at the drain is the real age";
  EXPECT_EQ(rx.rx_clock().drain_stamped(), 0u);
}

// A reader that stops before the queue is empty (the SDO client during commissioning returns on
// its answer) must not leave its clock reading to the next drain: A and B sent, only A read; C
// sent 200 ms later; the next drain gets B with its own receive time (between the reads around
// its send) and C within the reads around C's send, not at A's drain, 200 ms earlier, where the
// kept reading dated it (antiswayd's first-tick "drive heartbeat lost", drain_clock.hpp).
TEST(VcanSocketCanBus, ReaderStoppingEarlyLeavesNoStaleDrainTimeForTheNextDrain) {
  drivers::SocketCanBus tx(interface_name());
  drivers::SocketCanBus rx(interface_name());
  const drivers::CanFilter only = drivers::CanFilter::exact(0x323);
  rx.set_filters({&only, 1});
  CanFrame f;
  while (rx.receive(f)) {
  }
  const std::uint64_t before_ab = monotonic_ns();
  ASSERT_EQ(tx.send(frame(0x323, 1)), SendResult::kSent);
  ASSERT_EQ(tx.send(frame(0x323, 2)), SendResult::kSent);
  const std::uint64_t after_ab = monotonic_ns();
  sleep_ms(20);
  ASSERT_TRUE(rx.receive(f));  // A; B stays in the socket
  EXPECT_EQ(f.data[0], 1);
  const std::uint64_t a_read = monotonic_ns();
  sleep_ms(200);
  const std::uint64_t before_c = monotonic_ns();
  ASSERT_EQ(tx.send(frame(0x323, 3)), SendResult::kSent);
  const std::uint64_t after_c = monotonic_ns();
  sleep_ms(20);
  std::vector<CanFrame> got;
  while (rx.receive(f)) got.push_back(f);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].data[0], 2);
  EXPECT_GE(got[0].timestamp_ns, before_ab);
  EXPECT_LE(got[0].timestamp_ns, after_ab);
  EXPECT_EQ(got[1].data[0], 3);
  EXPECT_GT(got[1].timestamp_ns, a_read) << "dated at the stopped reader's drain";
  EXPECT_GE(got[1].timestamp_ns, before_c);
  EXPECT_LE(got[1].timestamp_ns, after_c);
  EXPECT_EQ(rx.rx_clock().clamped(), 0u);
  EXPECT_EQ(rx.rx_clock().drain_stamped(), 0u);
}

// Setting the wall clock while a frame waits in the socket (the VM is the test's own machine):
// the kernel stamped it on the old CLOCK_REALTIME, so converted with the new offset it would look
// 30 s old. The step is seen and the frame gets its drain time; after the clock is set back and
// the queue found empty, frames are converted exactly again.
TEST(VcanSocketCanBus, WallClockStepWhileAFrameWaitsFallsBackToTheDrainTime) {
  drivers::SocketCanBus tx(interface_name());
  drivers::SocketCanBus rx(interface_name());
  const drivers::CanFilter only = drivers::CanFilter::exact(0x323);
  rx.set_filters({&only, 1});
  CanFrame f;
  while (rx.receive(f)) {
  }
  ASSERT_EQ(tx.send(frame(0x323, 1)), SendResult::kSent);
  sleep_ms(20);
  constexpr time_t kStepS = 30;
  auto step_wall_clock = [](time_t seconds) {
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    now.tv_sec += seconds;
    return clock_settime(CLOCK_REALTIME, &now) == 0;
  };
  if (!step_wall_clock(kStepS)) GTEST_SKIP() << "cannot set CLOCK_REALTIME (not root?)";
  const std::uint64_t after_step = monotonic_ns();
  const bool received = rx.receive(f);
  const std::uint64_t after_drain = monotonic_ns();
  const bool restored = step_wall_clock(-kStepS);
  ASSERT_TRUE(restored);
  ASSERT_TRUE(received);
  EXPECT_EQ(rx.rx_clock().steps(), 1u);
  EXPECT_GE(f.timestamp_ns, after_step) << "the drain time, not 30 s before it";
  EXPECT_LE(f.timestamp_ns, after_drain);

  EXPECT_FALSE(rx.receive(f));  // queue empty: the step back is seen here, nothing waits
  EXPECT_EQ(rx.rx_clock().steps(), 2u);
  const std::uint64_t before_send = monotonic_ns();
  ASSERT_EQ(tx.send(frame(0x323, 2)), SendResult::kSent);
  const std::uint64_t after_send = monotonic_ns();
  ASSERT_TRUE(wait_until([&] { return rx.receive(f); }, 2000, [] {}));
  EXPECT_GE(f.timestamp_ns, before_send);
  EXPECT_LE(f.timestamp_ns, after_send);
  EXPECT_EQ(rx.rx_clock().steps(), 2u);
  EXPECT_EQ(rx.rx_clock().drain_stamped(), 1u);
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

const char* state_name(BusState s) {
  switch (s) {
    case BusState::kErrorActive:
      return "error-active";
    case BusState::kErrorWarning:
      return "error-warning";
    case BusState::kErrorPassive:
      return "error-passive";
    case BusState::kBusOff:
      return "bus-off";
    case BusState::kDown:
      return "down";
  }
  return "?";
}

// Sends `frame` with cansend and polls `bus` (receive() consumes error frames) until its state is
// `want` or 3 s have passed; returns whether it got there.
bool inject_and_wait(drivers::SocketCanBus& bus, const std::string& frame, BusState want) {
  if (cansend(frame) != 0) {
    ADD_FAILURE() << "cansend " << frame << " failed";
    return false;
  }
  return wait_until([&] { return bus.state() == want; }, 3000,
                    [&] {
                      CanFrame f;
                      while (bus.receive(f)) {
                      }
                    });
}

// The kernel (af_can.c) hands a frame whose can_id carries CAN_ERR_FLAG to the sockets whose
// CAN_RAW_ERR_FILTER has one of its class bits, whoever sent it; vcan loops every frame back. So
// frames from cansend play the controller's error frames here.
TEST(VcanSocketCanBus, InjectedErrorFramesDriveTheBusState) {
  drivers::SocketCanBus bus(interface_name());
  ASSERT_EQ(bus.state(), BusState::kErrorActive);
  // CAN_ERR_FLAG | CAN_ERR_BUSOFF, as can_bus_off() sends it.
  if (!inject_and_wait(bus, "20000040#0000000000000000", BusState::kBusOff)) {
    if (bus.counters().error_frames == 0) {
      GTEST_SKIP() << "this kernel's vcan did not deliver a user-sent CAN_ERR_FLAG frame to a "
                      "socket with CAN_RAW_ERR_FILTER (error_frames stayed 0)";
    }
    FAIL() << "error frame received but state is " << state_name(bus.state());
  }
  std::printf("injected bus-off error frame: delivered, state %s, error_frames %llu\n",
              state_name(bus.state()),
              static_cast<unsigned long long>(bus.counters().error_frames));
  EXPECT_TRUE(bus.last_error().bus_off);
  EXPECT_EQ(bus.error_counters().bus_off, 1u);
  EXPECT_EQ(bus.counters().error_frames, 1u);
  EXPECT_EQ(bus.counters().rx_frames, 0u);  // error frames are not data frames

  // CAN_ERR_RESTARTED, as can_restart() sends it.
  ASSERT_TRUE(inject_and_wait(bus, "20000100#0000000000000000", BusState::kErrorActive))
      << "state " << state_name(bus.state());
  EXPECT_TRUE(bus.last_error().restarted);
  EXPECT_EQ(bus.error_counters().restarts, 1u);

  // CAN_ERR_CRTL with data[1] = CAN_ERR_CRTL_TX_PASSIVE, then CAN_ERR_CRTL_ACTIVE.
  ASSERT_TRUE(inject_and_wait(bus, "20000004#0020000000000000", BusState::kErrorPassive))
      << "state " << state_name(bus.state());
  ASSERT_TRUE(inject_and_wait(bus, "20000004#0040000000000000", BusState::kErrorActive))
      << "state " << state_name(bus.state());
  // Bus-off left by the controller's own "back to error-active" status, too.
  ASSERT_TRUE(inject_and_wait(bus, "20000040#0000000000000000", BusState::kBusOff));
  ASSERT_TRUE(inject_and_wait(bus, "20000004#0040000000000000", BusState::kErrorActive));
  EXPECT_EQ(bus.counters().error_frames, 6u);

  // Data frames still come through the same socket, in between.
  ASSERT_EQ(cansend("123#CAFE"), 0);
  CanFrame got;
  ASSERT_TRUE(wait_until([&] { return bus.receive(got); }, 3000));
  EXPECT_EQ(got.id, 0x123u);
  EXPECT_EQ(got.len, 2);
  EXPECT_EQ(got.data[0], 0xCA);
}

TEST(VcanSocketCanBus, RecoverOnVcanIsRefusedWithTheKernelsReason) {
  drivers::SocketCanBus bus(interface_name());
  const auto start = std::chrono::steady_clock::now();
  const drivers::RecoveryResult r = bus.recover();
  const double took_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("recover() on %s: requested=%d, errno %d (%s), detail \"%s\", %.3f ms\n",
              interface_name(), r.requested ? 1 : 0, bus.recovery_errno(),
              std::strerror(bus.recovery_errno()), r.detail, took_ms);
  RecordProperty("recover_detail", r.detail);
  EXPECT_FALSE(r.requested) << r.detail;
  ASSERT_NE(r.detail, nullptr);
  EXPECT_NE(std::string(r.detail).find("refused"), std::string::npos) << r.detail;
  // vcan has no CAN controller: EOPNOTSUPP (or EINVAL); EPERM if this runs without root.
  const int e = bus.recovery_errno();
  EXPECT_TRUE(e == EOPNOTSUPP || e == EINVAL || e == EPERM) << std::strerror(e);
  EXPECT_EQ(bus.state(), BusState::kErrorActive);  // a refused restart changes nothing
  // A second request gets its own answer (not a stale one).
  const drivers::RecoveryResult again = bus.recover();
  EXPECT_FALSE(again.requested);
  EXPECT_STREQ(again.detail, r.detail);
}

// Brings the interface down for a test and up again however the test ends.
class LinkDown {
 public:
  explicit LinkDown(std::string iface) : iface_(std::move(iface)) {
    ok_ = run({"ip", "link", "set", iface_, "down"}) == 0;
  }
  ~LinkDown() { up(); }
  bool ok() const { return ok_; }
  bool up() {
    if (!ok_ || is_up_) return true;
    is_up_ = run({"ip", "link", "set", iface_, "up"}) == 0;
    return is_up_;
  }

 private:
  std::string iface_;
  bool ok_ = false;
  bool is_up_ = false;
};

TEST(VcanSocketCanBus, InterfaceDownIsKDownAndRecoverSeesItUpAgain) {
  drivers::SocketCanBus bus(interface_name());
  drivers::SocketCanBus peer(interface_name());
  LinkDown link(interface_name());
  if (!link.ok()) GTEST_SKIP() << "cannot set the interface down (not root?)";

  // The first send after the link went down may get the socket's pending ENETDOWN, the next one
  // meets the down interface itself: both say ENETDOWN.
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(bus.send(frame(0x323, i)), SendResult::kError);
    EXPECT_EQ(bus.last_errno(), ENETDOWN) << std::strerror(bus.last_errno());
    EXPECT_EQ(bus.state(), BusState::kDown) << state_name(bus.state());
  }
  drivers::RecoveryResult r = bus.recover();
  std::printf("recover() while down: requested=%d, \"%s\"\n", r.requested ? 1 : 0, r.detail);
  EXPECT_FALSE(r.requested);
  EXPECT_NE(std::string(r.detail).find("IFF_UP"), std::string::npos) << r.detail;
  EXPECT_EQ(bus.state(), BusState::kDown);

  ASSERT_TRUE(link.up());
  r = bus.recover();
  std::printf("recover() after up: requested=%d, \"%s\"\n", r.requested ? 1 : 0, r.detail);
  EXPECT_TRUE(r.requested) << r.detail;
  EXPECT_EQ(bus.state(), BusState::kErrorActive) << state_name(bus.state());
  ASSERT_EQ(bus.send(frame(0x324, 7)), SendResult::kSent) << std::strerror(bus.last_errno());
  // The peer's socket saw the link go down (pending ENETDOWN) but gets the frame afterwards.
  CanFrame got;
  ASSERT_TRUE(wait_until([&] { return peer.receive(got) && got.id == 0x324u; }, 3000));
  EXPECT_EQ(got.data[0], 7);
}

}  // namespace
}  // namespace antisway
