// Kernel receive stamps (CLOCK_REALTIME) on the loop's CLOCK_MONOTONIC (drivers/can/rx_clock.hpp),
// and frame ages judged by the receive time rather than the drain time. Every expected value is
// worked out by hand from the two clocks' readings.

#include <gtest/gtest.h>

#include <cstdint>

#include "drivers/can/inproc_bus.hpp"
#include "drivers/can/rx_clock.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"

namespace antisway::drivers {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;
// A wall clock in 2026 and a machine up for an hour: offset = realtime - monotonic.
constexpr std::int64_t kBootRealtimeNs = 1'798'000'000 * kS;

ClockSample at(std::int64_t monotonic_ns, std::int64_t step_ns = 0) {
  return {monotonic_ns, kBootRealtimeNs + monotonic_ns + step_ns};
}

TEST(RealtimeToMonotonic, StampIsTheReceiveTimeOnTheMonotonicClock) {
  RealtimeToMonotonic c;
  // Received at monotonic 3600.000 s (realtime kBoot + 3600 s), drained 40 ms later.
  const std::int64_t rx_mono = 3600 * kS;
  EXPECT_EQ(c.to_monotonic(kBootRealtimeNs + rx_mono, at(rx_mono + 40 * kMs)), rx_mono);
  EXPECT_EQ(c.offset_ns(), kBootRealtimeNs);
  EXPECT_EQ(c.steps(), 0u);
  EXPECT_EQ(c.drain_stamped(), 0u);
}

TEST(RealtimeToMonotonic, MissingStampGetsTheDrainTime) {
  RealtimeToMonotonic c;
  EXPECT_EQ(c.to_monotonic(0, at(5 * kS)), 5 * kS);
  EXPECT_EQ(c.drain_stamped(), 1u);
}

TEST(RealtimeToMonotonic, SlewWithinNtpLimitIsNotAStep) {
  RealtimeToMonotonic c;
  c.queue_empty(at(10 * kS));
  // 100 s later the wall clock gained 1.04 ms: 1 ms tolerance + 500 ppm of 100 s = 51 ms allowed.
  const std::int64_t now = 110 * kS;
  const std::int64_t slew = 1'040'000;
  const std::int64_t rx_realtime = kBootRealtimeNs + (now - 2 * kMs) + slew;
  EXPECT_EQ(c.to_monotonic(rx_realtime, at(now, slew)), now - 2 * kMs);
  EXPECT_EQ(c.steps(), 0u);
}

// The wall clock is set 10 s forward while two frames wait in the socket: converted with the new
// offset they would look 10 s old. They get the drain time until the queue is found empty; the
// frame after that is converted with the new offset.
TEST(RealtimeToMonotonic, StepForwardWhileFramesWaitUsesDrainTimeUntilQueueEmpty) {
  RealtimeToMonotonic c;
  const std::int64_t t0 = 100 * kS;
  c.queue_empty(at(t0));  // the tick before: offset kBoot
  const std::int64_t step = 10 * kS;
  // Both received at t0 + 0.3 ms and t0 + 0.6 ms with the old offset; the step at t0 + 0.8 ms;
  // drained at t0 + 1 ms and t0 + 1.01 ms.
  const std::int64_t drain1 = t0 + kMs, drain2 = t0 + kMs + 10'000;
  EXPECT_EQ(c.to_monotonic(kBootRealtimeNs + t0 + 300'000, at(drain1, step)), drain1);
  EXPECT_EQ(c.steps(), 1u);
  EXPECT_EQ(c.to_monotonic(kBootRealtimeNs + t0 + 600'000, at(drain2, step)), drain2);
  EXPECT_EQ(c.drain_stamped(), 2u);
  c.queue_empty(at(t0 + 2 * kMs, step));
  // Received after the step at t0 + 2.5 ms, drained at t0 + 3 ms: its true time.
  EXPECT_EQ(c.to_monotonic(kBootRealtimeNs + step + t0 + 2'500'000, at(t0 + 3 * kMs, step)),
            t0 + 2'500'000);
  EXPECT_EQ(c.steps(), 1u);
  EXPECT_EQ(c.drain_stamped(), 2u);
}

// Set 10 s back: the waiting frame's stamp would lie 10 s in the future; a step seen on an empty
// queue (a silent bus) distrusts nothing.
TEST(RealtimeToMonotonic, StepBackward) {
  RealtimeToMonotonic c;
  const std::int64_t t0 = 100 * kS;
  c.queue_empty(at(t0));
  EXPECT_EQ(c.to_monotonic(kBootRealtimeNs + t0 + 500'000, at(t0 + kMs, -10 * kS)), t0 + kMs);
  EXPECT_EQ(c.steps(), 1u);
  c.queue_empty(at(t0 + 2 * kMs, -10 * kS));
  c.queue_empty(at(t0 + 3 * kMs, -20 * kS));  // another step, seen while nothing waits
  EXPECT_EQ(c.steps(), 2u);
  const std::int64_t rx = t0 + 3'500'000;
  EXPECT_EQ(c.to_monotonic(kBootRealtimeNs - 20 * kS + rx, at(t0 + 4 * kMs, -20 * kS)), rx);
  EXPECT_EQ(c.drain_stamped(), 1u);
}

// Below the tolerance a step is not seen; a stamp that then lands after the drain is clamped to
// it, never handed out as a receive time in the future.
TEST(RealtimeToMonotonic, StampAfterTheDrainIsClampedToIt) {
  RealtimeToMonotonic c;
  const std::int64_t t0 = 100 * kS;
  c.queue_empty(at(t0));
  const std::int64_t back = -900'000;  // 0.9 ms back: within the 1 ms tolerance
  EXPECT_EQ(c.to_monotonic(kBootRealtimeNs + t0 + 500'000, at(t0 + kMs, back)), t0 + kMs);
  EXPECT_EQ(c.steps(), 0u);
  EXPECT_EQ(c.clamped(), 1u);
}

TEST(RealtimeToMonotonic, ClockSampleReadsBothClocks) {
  timespec mono{}, real{};
  clock_gettime(CLOCK_MONOTONIC, &mono);
  clock_gettime(CLOCK_REALTIME, &real);
  const ClockSample s = clock_sample();
  // Read after the two above: not before them (the clocks only move forward here).
  EXPECT_GE(s.monotonic_ns, static_cast<std::int64_t>(mono.tv_sec) * kS + mono.tv_nsec);
  EXPECT_GE(s.realtime_ns, static_cast<std::int64_t>(real.tv_sec) * kS + real.tv_nsec);
}

CanFrame slope_frame() {
  CanFrame f;
  f.id = 0x182;  // TPDO1 of node 2
  f.len = 2;
  f.data = {0x10, 0x00};
  return f;
}

// The in-process bus stamps a frame when it is sent; a receiver that drains it 15 ms later still
// judges it by that time: a 20 ms stale timeout flips 20 ms after the send, not 20 ms after the
// drain (which it would at 35 ms with drain-time stamps).
TEST(FrameAge, StalenessFlipsAtTheReceiveTimePlusTimeout) {
  InprocBus bus;
  std::uint64_t clock_ns = 7 * kS;
  bus.set_clock([&] { return clock_ns; });
  auto device = bus.attach("inclinometer");
  auto loop = bus.attach("daemon");
  Cia410InclinometerConfig config;
  config.stale_after_ns = 20 * kMs;
  Cia410Inclinometer inclinometer(config);

  const std::uint64_t sent_ns = clock_ns;
  ASSERT_EQ(device->send(slope_frame()), SendResult::kSent);
  clock_ns += 15 * kMs;  // the loop is late: it drains 15 ms after the frame arrived
  CanFrame got;
  ASSERT_TRUE(loop->receive(got));
  EXPECT_EQ(got.timestamp_ns, sent_ns);
  const std::uint64_t drained_ns = clock_ns;
  EXPECT_EQ(inclinometer.on_frame(got, drained_ns), InclinometerFrameStatus::kSlope);
  EXPECT_EQ(inclinometer.read(drained_ns).time_ns, sent_ns);
  EXPECT_EQ(inclinometer.read(sent_ns + 20 * kMs).status, InclinometerStatus::kOk);
  EXPECT_EQ(inclinometer.read(sent_ns + 20 * kMs + 1).status, InclinometerStatus::kStale);
}

TEST(FrameAge, SocketStampConvertedThenJudged) {
  // A SocketCAN frame received at monotonic 50.000 s, drained at 50.030 s: 30 ms old on arrival
  // in the loop, stale (20 ms timeout) from 50.020 s on although it was drained after that.
  RealtimeToMonotonic c;
  const std::int64_t rx = 50 * kS;
  CanFrame f = slope_frame();
  f.timestamp_ns =
      static_cast<std::uint64_t>(c.to_monotonic(kBootRealtimeNs + rx, at(rx + 30 * kMs)));
  Cia410InclinometerConfig config;
  config.stale_after_ns = 20 * kMs;
  Cia410Inclinometer inclinometer(config);
  inclinometer.on_frame(f, static_cast<std::uint64_t>(rx + 30 * kMs));
  EXPECT_EQ(inclinometer.read(static_cast<std::uint64_t>(rx + 30 * kMs)).status,
            InclinometerStatus::kStale);
  EXPECT_EQ(inclinometer.read(static_cast<std::uint64_t>(rx + 20 * kMs)).status,
            InclinometerStatus::kOk);
}

TEST(InprocBusClock, MonotonicClockIsClockMonotonic) {
  InprocBus bus;
  bus.set_clock(InprocBus::monotonic_clock());
  auto a = bus.attach("a");
  auto b = bus.attach("b");
  timespec before{}, after{};
  clock_gettime(CLOCK_MONOTONIC, &before);
  ASSERT_EQ(a->send(slope_frame()), SendResult::kSent);
  clock_gettime(CLOCK_MONOTONIC, &after);
  CanFrame got;
  ASSERT_TRUE(b->receive(got));
  EXPECT_GE(got.timestamp_ns, static_cast<std::uint64_t>(before.tv_sec * kS + before.tv_nsec));
  EXPECT_LE(got.timestamp_ns, static_cast<std::uint64_t>(after.tv_sec * kS + after.tv_nsec));
}

}  // namespace
}  // namespace antisway::drivers
