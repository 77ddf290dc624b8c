// SpscQueue: order, capacity, drop counting; and a producer/consumer pair (ThreadSanitizer in CI).
#include <gtest/gtest.h>

#include <cstdint>
#include <thread>
#include <vector>

#include "common/rt/spsc_queue.hpp"

namespace antisway::rt {
namespace {

RtEvent event(std::uint32_t code) {
  RtEvent e;
  e.time_ns = 1000 * static_cast<std::int64_t>(code);
  e.code = code;
  e.value_a = code * 0.5;
  e.value_b = -static_cast<double>(code);
  return e;
}

TEST(SpscQueue, HoldsExactlyItsCapacityAndCountsEachDrop) {
  SpscQueue<RtEvent, 4> queue;
  for (std::uint32_t c = 1; c <= 4; ++c) EXPECT_TRUE(queue.push(event(c))) << c;
  EXPECT_EQ(queue.size(), 4u);
  EXPECT_FALSE(queue.push(event(5)));
  EXPECT_FALSE(queue.push(event(6)));
  EXPECT_EQ(queue.dropped(), 2u);

  RtEvent out;
  for (std::uint32_t c = 1; c <= 4; ++c) {
    ASSERT_TRUE(queue.pop(out));
    EXPECT_EQ(out.code, c) << "first in, first out; the dropped ones never appear";
    EXPECT_EQ(out.time_ns, 1000 * static_cast<std::int64_t>(c));
    EXPECT_EQ(out.value_a, c * 0.5);
    EXPECT_EQ(out.value_b, -static_cast<double>(c));
  }
  EXPECT_FALSE(queue.pop(out));
  EXPECT_TRUE(queue.push(event(7))) << "room again after popping";
  EXPECT_EQ(queue.dropped(), 2u);
}

TEST(SpscQueue, DrainHandsOverEverythingInOrder) {
  SpscQueue<RtEvent, 8> queue;
  for (std::uint32_t c = 10; c < 15; ++c) queue.push(event(c));
  std::vector<std::uint32_t> codes;
  EXPECT_EQ(queue.drain([&](const RtEvent& e) { codes.push_back(e.code); }), 5u);
  EXPECT_EQ(codes, (std::vector<std::uint32_t>{10, 11, 12, 13, 14}));
  EXPECT_EQ(queue.size(), 0u);
}

TEST(SpscQueue, ProducerAndConsumerThreadsLoseNothingUncounted) {
  constexpr std::uint32_t kPushes = 500'000;
  SpscQueue<RtEvent, 64> queue;
  std::uint32_t accepted = 0;
  std::thread producer([&] {
    for (std::uint32_t c = 1; c <= kPushes; ++c) accepted += queue.push(event(c)) ? 1 : 0;
    RtEvent end;
    end.code = 0;  // end marker, pushed until it fits
    while (!queue.push(end)) {
    }
  });

  std::uint32_t received = 0;
  std::uint32_t last = 0;
  std::uint32_t out_of_order = 0;
  std::uint32_t corrupted = 0;
  RtEvent e;
  for (;;) {
    if (!queue.pop(e)) continue;
    if (e.code == 0) break;
    ++received;
    if (e.code <= last) ++out_of_order;
    if (e.value_b != -static_cast<double>(e.code)) ++corrupted;
    last = e.code;
  }
  producer.join();

  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(corrupted, 0u);
  EXPECT_EQ(received, accepted);
  // The end marker's failed attempts count as drops too.
  EXPECT_GE(queue.dropped(), std::uint64_t{kPushes - accepted});
}

}  // namespace
}  // namespace antisway::rt
