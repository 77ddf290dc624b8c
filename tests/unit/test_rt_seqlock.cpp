// Seqlock: single-threaded semantics, then one writer and two readers hammering it (run under
// ThreadSanitizer in CI).
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "common/rt/seqlock.hpp"

namespace antisway::rt {
namespace {

// 31 x 8 + 4 bytes: not a whole number of words, to exercise the tail copy, and long enough that
// reads and writes overlap often (a seqlock without its second sequence check fails here).
struct Odd {
  std::array<std::uint64_t, 31> wide{};
  std::uint32_t narrow = 0;
  static Odd of(std::uint64_t n) {
    Odd v;
    v.wide.fill(n);
    v.narrow = static_cast<std::uint32_t>(n);
    return v;
  }
  bool consistent() const {
    for (const std::uint64_t w : wide) {
      if (w != wide[0]) return false;
    }
    return narrow == static_cast<std::uint32_t>(wide[0]);
  }
};

TEST(Seqlock, HoldsTheInitialValueThenTheLastWrite) {
  Seqlock<Odd> lock(Odd::of(7));
  EXPECT_EQ(lock.read().wide[0], 7u);
  EXPECT_EQ(lock.writes(), 0u);
  lock.write(Odd::of(8));
  lock.write(Odd::of(9));
  const Odd v = lock.read();
  EXPECT_TRUE(v.consistent());
  EXPECT_EQ(v.wide[30], 9u);
  EXPECT_EQ(v.narrow, 9u);
  EXPECT_EQ(lock.writes(), 2u);
}

TEST(Seqlock, TryReadSucceedsWhenNoWriteIsInProgress) {
  Seqlock<double> lock;
  double out = -1.0;
  ASSERT_TRUE(lock.try_read(out));
  EXPECT_EQ(out, 0.0) << "default-constructed value";
  lock.write(2.5);
  ASSERT_TRUE(lock.try_read(out));
  EXPECT_EQ(out, 2.5);
}

TEST(Seqlock, ReadersNeverSeeATornOrOlderValue) {
  constexpr std::uint64_t kWrites = 1'000'000;
  Seqlock<Odd> lock;
  std::atomic<bool> writer_done{false};
  struct ReaderResult {
    std::uint64_t reads = 0, torn = 0, backwards = 0, last = 0;
  };
  std::vector<ReaderResult> results(2);
  std::vector<std::thread> readers;
  for (ReaderResult& r : results) {
    readers.emplace_back([&lock, &r, &writer_done] {
      std::uint64_t reads_after_done = 0;
      while (r.last < kWrites) {
        if (writer_done.load(std::memory_order_acquire) && ++reads_after_done > 1000) break;
        const Odd v = lock.read();
        ++r.reads;
        if (!v.consistent()) ++r.torn;
        if (v.wide[0] < r.last) ++r.backwards;
        r.last = v.wide[0];
      }
    });
  }
  for (std::uint64_t n = 1; n <= kWrites; ++n) lock.write(Odd::of(n));
  writer_done.store(true, std::memory_order_release);
  for (std::thread& t : readers) t.join();

  for (const ReaderResult& r : results) {
    EXPECT_EQ(r.torn, 0u);
    EXPECT_EQ(r.backwards, 0u);
    EXPECT_EQ(r.last, kWrites);
    EXPECT_GT(r.reads, 0u);
  }
  EXPECT_EQ(lock.writes(), kWrites);
}

}  // namespace
}  // namespace antisway::rt
