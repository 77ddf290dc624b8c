// LatencyHistogram: bucket layout, percentiles of a hand-computed distribution, text, and a
// concurrent snapshot (ThreadSanitizer in CI).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

#include "common/rt/histogram.hpp"

namespace antisway::rt {
namespace {

using S = HistogramSnapshot;

TEST(LatencyHistogram, BucketEdgesFollowTheThreeResolutions) {
  EXPECT_EQ(S::bucket_of(-5), 0u);
  EXPECT_EQ(S::bucket_of(0), 0u);
  EXPECT_EQ(S::bucket_of(999), 0u);
  EXPECT_EQ(S::bucket_of(1'000), 1u);
  EXPECT_EQ(S::bucket_of(999'999), 999u);
  EXPECT_EQ(S::bucket_of(1'000'000), 1000u);  // 10 us wide from 1 ms
  EXPECT_EQ(S::bucket_of(1'009'999), 1000u);
  EXPECT_EQ(S::bucket_of(1'010'000), 1001u);
  EXPECT_EQ(S::bucket_of(9'999'999), 1899u);
  EXPECT_EQ(S::bucket_of(10'000'000), 1900u);  // 100 us wide from 10 ms
  EXPECT_EQ(S::bucket_of(99'999'999), 2799u);
  EXPECT_EQ(S::bucket_of(100'000'000), 2800u);  // overflow
  EXPECT_EQ(S::bucket_of(INT64_MAX), S::kOverflowBucket);
  EXPECT_EQ(S::kOverflowBucket, 2800u);

  EXPECT_EQ(S::bucket_lower_ns(1), 1'000);
  EXPECT_EQ(S::bucket_upper_ns(999), 1'000'000);
  EXPECT_EQ(S::bucket_lower_ns(1001), 1'010'000);
  EXPECT_EQ(S::bucket_upper_ns(1899), 10'000'000);
  EXPECT_EQ(S::bucket_lower_ns(1901), 10'100'000);
  EXPECT_EQ(S::bucket_upper_ns(2799), 100'000'000);
  EXPECT_EQ(S::bucket_lower_ns(2800), 100'000'000);
  // Every bucket's lower edge maps back to that bucket.
  for (std::size_t b = 0; b < S::kBuckets; ++b) ASSERT_EQ(S::bucket_of(S::bucket_lower_ns(b)), b);
}

TEST(LatencyHistogram, EmptyHistogramReportsZeros) {
  LatencyHistogram h;
  const S s = h.snapshot();
  EXPECT_EQ(s.count(), 0u);
  EXPECT_EQ(s.p50_ns(), 0);
  EXPECT_EQ(s.max_ns(), 0);
  EXPECT_EQ(s.min_ns(), 0);
  EXPECT_EQ(s.mean_ns(), 0.0);
  EXPECT_EQ(s.summary(), "n=0");
}

// 1000 samples: 900 x 5 us, 90 x 50 us, 9 x 500 us, 1 x 5 ms. Sorted, ranks 1..900 are 5 us,
// 901..990 are 50 us, 991..999 are 500 us and rank 1000 is 5 ms.
TEST(LatencyHistogram, PercentilesOfAHandComputedDistribution) {
  LatencyHistogram h;
  for (int i = 0; i < 900; ++i) h.record(5'000);
  for (int i = 0; i < 90; ++i) h.record(50'000);
  for (int i = 0; i < 9; ++i) h.record(500'000);
  h.record(5'000'000);
  const S s = h.snapshot();

  EXPECT_EQ(s.count(), 1000u);
  // Reported as the upper edge of the bucket holding the nearest-rank value.
  EXPECT_EQ(s.p50_ns(), 6'000);                // rank 500: 5 us, bucket [5, 6) us
  EXPECT_EQ(s.percentile_ns(0.9), 6'000);      // rank 900: still 5 us
  EXPECT_EQ(s.percentile_ns(0.901), 51'000);   // rank 901: 50 us
  EXPECT_EQ(s.p99_ns(), 51'000);               // rank 990: 50 us
  EXPECT_EQ(s.percentile_ns(0.991), 501'000);  // rank 991: 500 us
  EXPECT_EQ(s.p999_ns(), 501'000);             // rank 999: 500 us
  EXPECT_EQ(s.percentile_ns(1.0), 5'000'000) << "bucket [5, 5.01) ms clamped to the exact max";
  EXPECT_EQ(s.percentile_ns(0.0), 6'000) << "rank 1";
  EXPECT_EQ(s.max_ns(), 5'000'000);
  EXPECT_EQ(s.min_ns(), 5'000);
  // (900 * 5 + 90 * 50 + 9 * 500 + 5000) us / 1000 = 18.5 us
  EXPECT_DOUBLE_EQ(s.mean_ns(), 18'500.0);
  EXPECT_EQ(s.bucket_count(5), 900u);
  EXPECT_EQ(s.bucket_count(50), 90u);
  EXPECT_EQ(s.bucket_count(500), 9u);
  EXPECT_EQ(s.bucket_count(1400), 1u);  // 5 ms = 1 ms + 400 x 10 us

  EXPECT_EQ(s.summary(),
            "n=1000 min=5us p50=6us p99=51us p99.9=501us max=5000us mean=18.500us overflow=0");
  EXPECT_EQ(s.buckets_text(),
            "[5us, 6us): 900\n[50us, 51us): 90\n[500us, 501us): 9\n[5000us, 5010us): 1\n");
}

TEST(LatencyHistogram, OverflowAndNegativeValues) {
  LatencyHistogram h;
  h.record(-300);         // a clock step backwards counts as zero latency
  h.record(250'000'000);  // 250 ms
  const S s = h.snapshot();
  EXPECT_EQ(s.count(), 2u);
  EXPECT_EQ(s.bucket_count(0), 1u);
  EXPECT_EQ(s.bucket_count(S::kOverflowBucket), 1u);
  EXPECT_EQ(s.min_ns(), 0);
  EXPECT_EQ(s.max_ns(), 250'000'000);
  EXPECT_EQ(s.percentile_ns(1.0), 250'000'000) << "overflow bucket reports the exact max";
  EXPECT_EQ(s.p50_ns(), 1'000);
  EXPECT_NE(s.summary().find("overflow=1"), std::string::npos);
  EXPECT_NE(s.buckets_text().find("[100000us, inf): 1"), std::string::npos);
}

TEST(LatencyHistogram, SnapshotsWhileRecordingAreMonotonicAndEndExact) {
  constexpr int kRecords = 200'000;
  LatencyHistogram h;
  std::atomic<bool> writer_done{false};
  std::thread writer([&] {
    for (int i = 0; i < kRecords; ++i) h.record((i % 2000) * 1'000);  // 0 .. 1.999 ms
    writer_done.store(true, std::memory_order_release);
  });
  S s;
  std::uint64_t previous = 0;
  std::uint64_t decreased = 0;
  std::uint64_t max_below_highest = 0;
  std::uint64_t snapshots_after_done = 0;
  while (previous < static_cast<std::uint64_t>(kRecords)) {
    if (writer_done.load(std::memory_order_acquire) && ++snapshots_after_done > 10) break;
    h.snapshot_into(s);
    const std::uint64_t n = s.count();
    if (n < previous) ++decreased;
    // The max is published before the bucket count it covers.
    std::size_t highest = S::kBuckets;
    for (std::size_t b = 0; b < S::kBuckets; ++b) {
      if (s.bucket_count(b) > 0) highest = b;
    }
    if (highest < S::kBuckets && s.max_ns() < S::bucket_lower_ns(highest)) ++max_below_highest;
    previous = n;
  }
  writer.join();
  h.snapshot_into(s);
  EXPECT_EQ(decreased, 0u);
  EXPECT_EQ(max_below_highest, 0u);
  EXPECT_EQ(s.count(), static_cast<std::uint64_t>(kRecords));
  EXPECT_EQ(s.max_ns(), 1'999'000);
  EXPECT_EQ(s.bucket_count(0), 100u);
}

}  // namespace
}  // namespace antisway::rt
