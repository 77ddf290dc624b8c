// LatestMailbox (triple buffer): single-threaded semantics, then two threads hammering it (run
// under ThreadSanitizer in CI).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "common/rt/latest_mailbox.hpp"

namespace antisway::rt {
namespace {

// Every field carries the same number, so a torn copy (fields from two writes) is detectable.
struct Stamped {
  std::array<std::uint64_t, 9> fields{};
  static Stamped of(std::uint64_t n) {
    Stamped s;
    s.fields.fill(n);
    return s;
  }
  bool consistent() const {
    for (const std::uint64_t f : fields) {
      if (f != fields[0]) return false;
    }
    return true;
  }
};

TEST(LatestMailbox, NothingToReadOrPeekBeforeTheFirstWrite) {
  LatestMailbox<Stamped> box;
  Stamped out = Stamped::of(77);
  EXPECT_FALSE(box.read(out));
  EXPECT_FALSE(box.peek(out));
  EXPECT_EQ(out.fields[0], 77u) << "a failed read must leave the output alone";
  EXPECT_EQ(box.reader_sequence(), 0u);
  EXPECT_EQ(box.writes(), 0u);
}

TEST(LatestMailbox, ReadReportsEachNewValueOnce) {
  LatestMailbox<int> box;
  int out = 0;
  box.write(10);
  EXPECT_TRUE(box.read(out));
  EXPECT_EQ(out, 10);
  EXPECT_EQ(box.reader_sequence(), 1u);
  out = -1;
  EXPECT_FALSE(box.read(out)) << "no write since the last read";
  EXPECT_EQ(out, -1);
  EXPECT_TRUE(box.peek(out)) << "peek still gives the latest value";
  EXPECT_EQ(out, 10);
}

TEST(LatestMailbox, OnlyTheNewestOfSeveralWritesIsSeen) {
  LatestMailbox<int> box;
  for (int v = 1; v <= 5; ++v) box.write(v * 100);
  int out = 0;
  EXPECT_TRUE(box.read(out));
  EXPECT_EQ(out, 500);
  EXPECT_EQ(box.reader_sequence(), 5u) << "the sequence shows four values were overwritten";
  EXPECT_EQ(box.writes(), 5u);
  EXPECT_FALSE(box.read(out));
}

TEST(LatestMailbox, PeekDoesNotConsumeNewness) {
  LatestMailbox<int> box;
  box.write(1);
  int out = 0;
  EXPECT_TRUE(box.peek(out));
  EXPECT_EQ(out, 1);
  out = 0;
  EXPECT_TRUE(box.read(out)) << "peek saw the value first, but read() has not reported it yet";
  EXPECT_EQ(out, 1);
  EXPECT_FALSE(box.read(out));
  box.write(2);
  EXPECT_TRUE(box.peek(out));
  EXPECT_EQ(out, 2);
  EXPECT_TRUE(box.peek(out));
  EXPECT_EQ(out, 2);
  EXPECT_TRUE(box.read(out));
  EXPECT_FALSE(box.read(out));
}

TEST(LatestMailbox, AlternatingWritesAndReadsCycleThroughAllSlots) {
  // Exercises every index hand-over pattern for many rounds, single-threaded.
  LatestMailbox<Stamped> box;
  Stamped out;
  for (std::uint64_t n = 1; n <= 100; ++n) {
    for (std::uint64_t k = 0; k < n % 3; ++k) box.write(Stamped::of(n * 10 + k));
    box.write(Stamped::of(n * 10 + 9));
    ASSERT_TRUE(box.read(out));
    ASSERT_EQ(out.fields[0], n * 10 + 9);
    ASSERT_TRUE(out.consistent());
  }
}

TEST(LatestMailbox, TwoThreadsNeverSeeATornOrOlderValue) {
  constexpr std::uint64_t kWrites = 1'000'000;
  LatestMailbox<Stamped> box;
  std::atomic<bool> writer_done{false};
  std::thread writer([&] {
    for (std::uint64_t n = 1; n <= kWrites; ++n) box.write(Stamped::of(n));
    writer_done.store(true, std::memory_order_release);
  });

  std::uint64_t last = 0;
  std::uint64_t reads = 0;
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  std::uint64_t sequence_mismatch = 0;
  std::uint64_t polls_after_done = 0;
  Stamped out;
  for (std::uint64_t poll = 0; last < kWrites; ++poll) {
    // Bounded, so a mailbox that loses the last value fails instead of hanging.
    if (writer_done.load(std::memory_order_acquire) && ++polls_after_done > 1000) break;
    const bool fresh = (poll % 2 == 0) ? box.read(out) : box.peek(out);
    if (!fresh) continue;
    ++reads;
    if (!out.consistent()) ++torn;
    if (out.fields[0] < last) ++backwards;
    if (out.fields[0] != box.reader_sequence()) ++sequence_mismatch;
    last = out.fields[0];
  }
  writer.join();

  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(sequence_mismatch, 0u) << "the sequence counter must travel with its value";
  EXPECT_EQ(last, kWrites);
  EXPECT_EQ(box.writes(), kWrites);
  // The loop may have ended on a peek(), which leaves the last value new for read(): then read()
  // gives exactly that value once. After that nothing new remains.
  if (box.read(out)) {
    EXPECT_EQ(out.fields[0], kWrites) << "only the peeked last value may remain";
  }
  EXPECT_FALSE(box.read(out)) << "the last value was read; nothing new remains";
}

TEST(LatestMailbox, ReadReturnsStrictlyIncreasingSequencesUnderContention) {
  constexpr std::uint64_t kWrites = 300'000;
  LatestMailbox<std::uint64_t> box;
  std::atomic<bool> writer_done{false};
  std::thread writer([&] {
    for (std::uint64_t n = 1; n <= kWrites; ++n) box.write(n);
    writer_done.store(true, std::memory_order_release);
  });
  std::uint64_t last = 0;
  std::uint64_t not_increasing = 0;
  std::uint64_t out = 0;
  std::uint64_t polls_after_done = 0;
  while (last < kWrites) {
    if (writer_done.load(std::memory_order_acquire) && ++polls_after_done > 1000) break;
    if (!box.read(out)) continue;
    if (out <= last) ++not_increasing;  // read() reports only values newer than the last one
    last = out;
  }
  writer.join();
  EXPECT_EQ(not_increasing, 0u);
  EXPECT_EQ(last, kWrites);
}

}  // namespace
}  // namespace antisway::rt
