// When a socket's drain reads the clocks for its frames' receive stamps (drivers/can/
// drain_clock.hpp), and what a reader that stops before the queue is empty leaves behind. The
// clocks are scripted; every expected time is worked out by hand from the frames' receive times.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <span>

#include "drivers/can/drain_clock.hpp"
#include "drivers/canopen/heartbeat.hpp"

namespace antisway::drivers {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;
// A wall clock in 2026 and a machine up for a while: realtime = monotonic + kBootRealtimeNs.
constexpr std::int64_t kBootRealtimeNs = 1'798'000'000 * kS;

// The two clocks at a monotonic time set by the test; `step_ns` is how far the wall clock was set.
class ScriptedClocks final : public ClockReader {
 public:
  ClockSample read() noexcept override {
    return {monotonic_ns, kBootRealtimeNs + monotonic_ns + step_ns};
  }
  std::int64_t monotonic_ns = 0;
  std::int64_t step_ns = 0;
};

// The kernel's stamp of a frame received at monotonic `t` (CLOCK_REALTIME then).
std::int64_t stamp(std::int64_t t, std::int64_t step_ns = 0) {
  return kBootRealtimeNs + t + step_ns;
}

// antiswayd's start in the test VM: commissioning's SDO client reads its last answer and stops
// (the queue not yet found empty); the loop's first tick comes 2.13 s later and drains the 21
// heartbeats the drive sent meanwhile (every 100 ms from 10.1 s to 12.1 s). Each keeps its own
// receive time, and the heartbeat consumer (2 s, the test's relaxed timeout) finds the drive
// alive: its last heartbeat is 30 ms old. Dated with the sample from commissioning's read they
// would all be 10.001 s, 2.129 s old: "drive heartbeat lost" on the first tick.
TEST(DrainClock, ReaderStoppingBeforeTheQueueIsEmptyLeavesNoStaleDrainTime) {
  ScriptedClocks clocks;
  DrainClock drain(clocks);
  clocks.monotonic_ns = 10 * kS + 1 * kMs;
  EXPECT_EQ(drain.frame(stamp(10 * kS)), 10 * kS);  // the SDO answer; the reader stops here

  canopen::HeartbeatConsumer consumer;
  consumer.watch(1, 2 * kS);
  const std::int64_t tick_ns = 12 * kS + 130 * kMs;
  clocks.monotonic_ns = tick_ns;
  for (int i = 1; i <= 21; ++i) {
    const std::int64_t received = 10 * kS + i * 100 * kMs;
    CanFrame f = canopen::heartbeat_frame(1, canopen::NmtState::kOperational);
    f.timestamp_ns = static_cast<std::uint64_t>(drain.frame(stamp(received)));
    ASSERT_EQ(static_cast<std::int64_t>(f.timestamp_ns), received) << "heartbeat " << i;
    consumer.on_frame(f, static_cast<std::uint64_t>(tick_ns));
  }
  drain.queue_empty();
  std::array<canopen::HeartbeatEvent, 1> events{};
  EXPECT_EQ(consumer.check_timeouts(static_cast<std::uint64_t>(tick_ns), std::span(events)), 0u);
  EXPECT_EQ(consumer.status(1).last_heartbeat_ns, static_cast<std::uint64_t>(12 * kS + 100 * kMs));
  EXPECT_EQ(drain.converter().clamped(), 0u);
  EXPECT_EQ(drain.converter().drain_stamped(), 0u);
}

// A drain whose frames all waited before it started reads the clocks once, and once more at the
// empty queue: three frames received 9, 5 and 1 ms before the tick at 50 s.
TEST(DrainClock, OneSampleForFramesThatWaitedBeforeTheDrain) {
  ScriptedClocks clocks;
  DrainClock drain(clocks);
  clocks.monotonic_ns = 50 * kS;
  EXPECT_EQ(drain.frame(stamp(50 * kS - 9 * kMs)), 50 * kS - 9 * kMs);
  clocks.monotonic_ns += 20'000;  // each read takes a while
  EXPECT_EQ(drain.frame(stamp(50 * kS - 5 * kMs)), 50 * kS - 5 * kMs);
  clocks.monotonic_ns += 20'000;
  EXPECT_EQ(drain.frame(stamp(50 * kS - 1 * kMs)), 50 * kS - 1 * kMs);
  EXPECT_EQ(drain.samples(), 1u);
  drain.queue_empty();
  EXPECT_EQ(drain.samples(), 2u);
}

// A frame that arrives while the drain runs, after its clocks were read (at 50.000 s): received
// at 50.0004 s and read at 50.0005 s, it gets its own receive time, not the sample's 50.000 s.
TEST(DrainClock, FrameArrivingDuringTheDrainIsNotDatedAtItsStart) {
  ScriptedClocks clocks;
  DrainClock drain(clocks);
  clocks.monotonic_ns = 50 * kS;
  EXPECT_EQ(drain.frame(stamp(50 * kS - 3 * kMs)), 50 * kS - 3 * kMs);
  clocks.monotonic_ns = 50 * kS + 500'000;
  EXPECT_EQ(drain.frame(stamp(50 * kS + 400'000)), 50 * kS + 400'000);
  EXPECT_EQ(drain.samples(), 2u);
  EXPECT_EQ(drain.converter().clamped(), 0u);
}

// The wall clock set 10 s forward at 11 s, after a reader stopped at 10.001 s: a frame received
// at 11.5 s (stamped 10 s ahead) and drained at 12 s is newer than the kept sample, so the clocks
// are read again, the step is seen and the frame gets its drain time (12 s), not 10.001 s or an
// age of -10 s.
TEST(DrainClock, StepAfterAStoppedReaderIsStillSeen) {
  ScriptedClocks clocks;
  DrainClock drain(clocks);
  clocks.monotonic_ns = 10 * kS + 1 * kMs;
  EXPECT_EQ(drain.frame(stamp(10 * kS)), 10 * kS);
  clocks.step_ns = 10 * kS;
  clocks.monotonic_ns = 12 * kS;
  EXPECT_EQ(drain.frame(stamp(11 * kS + 500 * kMs, clocks.step_ns)), 12 * kS);
  EXPECT_EQ(drain.converter().steps(), 1u);
  drain.queue_empty();
  clocks.monotonic_ns = 12 * kS + 10 * kMs;
  EXPECT_EQ(drain.frame(stamp(12 * kS + 5 * kMs, clocks.step_ns)), 12 * kS + 5 * kMs);
}

}  // namespace
}  // namespace antisway::drivers
