// Fixed-bucket latency histogram, written by one thread (the RT loop), read by others.
// Hand-written: no Debian package has a C or C++ HDR histogram (bookworm packages HdrHistogram's
// Go and Java ports only), and this one records without allocating or read-modify-writes.
//
// Buckets: 1 us wide below 1 ms, 10 us wide below 10 ms, 100 us wide below 100 ms, then one
// overflow bucket. record() is wait-free and allocation-free (relaxed loads and stores of atomics,
// no read-modify-write since there is one writer). snapshot() copies the counters from any thread;
// the copy is not one instant across buckets (a record() may land in between), which only shifts
// a count by one: percentiles are computed from the copied buckets alone, so they are always
// consistent with the copied count.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

namespace antisway::rt {

class LatencyHistogram;

// A plain copy of a histogram, for computing statistics and rendering text (not for the RT loop).
class HistogramSnapshot {
 public:
  static constexpr std::size_t kFineBuckets = 1000;   // [0, 1 ms) by 1 us
  static constexpr std::size_t kMediumBuckets = 900;  // [1 ms, 10 ms) by 10 us
  static constexpr std::size_t kCoarseBuckets = 900;  // [10 ms, 100 ms) by 100 us
  static constexpr std::size_t kBuckets = kFineBuckets + kMediumBuckets + kCoarseBuckets + 1;
  static constexpr std::size_t kOverflowBucket = kBuckets - 1;
  static constexpr std::int64_t kOverflowFrom_ns = 100'000'000;

  // Bucket holding a value (negative values count as 0).
  static std::size_t bucket_of(std::int64_t value_ns) noexcept;
  // Lower bound (inclusive) and upper bound (exclusive) of a bucket; the overflow bucket's upper
  // bound is reported as INT64_MAX.
  static std::int64_t bucket_lower_ns(std::size_t bucket) noexcept;
  static std::int64_t bucket_upper_ns(std::size_t bucket) noexcept;

  std::uint64_t count() const noexcept;
  std::uint64_t bucket_count(std::size_t bucket) const noexcept { return buckets_[bucket]; }
  std::int64_t max_ns() const noexcept { return max_ns_; }  // exact; 0 if empty
  std::int64_t min_ns() const noexcept { return min_ns_; }  // exact; 0 if empty
  double mean_ns() const noexcept;                          // exact; 0 if empty

  // Nearest-rank percentile, q in [0, 1]: the upper bound of the bucket holding the value of rank
  // ceil(q * count), clamped to the exact max (so it never under-reports a latency, by at most one
  // bucket width). 0 if empty.
  std::int64_t percentile_ns(double q) const noexcept;
  std::int64_t p50_ns() const noexcept { return percentile_ns(0.50); }
  std::int64_t p99_ns() const noexcept { return percentile_ns(0.99); }
  std::int64_t p999_ns() const noexcept { return percentile_ns(0.999); }

  // One line: "n=1000 min=5us p50=6us p99=51us p99.9=501us max=5000us mean=...us overflow=0".
  std::string summary() const;
  // Non-empty buckets, one per line: "[lower, upper) us: count".
  std::string buckets_text() const;

 private:
  friend class LatencyHistogram;
  std::array<std::uint64_t, kBuckets> buckets_{};
  std::int64_t max_ns_ = 0;
  std::int64_t min_ns_ = 0;
  std::int64_t sum_ns_ = 0;
  std::uint64_t recorded_ = 0;  // count() comes from the buckets; this only serves the mean
};

class LatencyHistogram {
 public:
  LatencyHistogram() = default;
  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  // Writer thread only. Wait-free, no allocation.
  void record(std::int64_t value_ns) noexcept;

  // Any thread.
  HistogramSnapshot snapshot() const noexcept;
  void snapshot_into(HistogramSnapshot& out) const noexcept;  // without a 22 KiB return copy

 private:
  static void bump(std::atomic<std::uint64_t>& counter, std::uint64_t by) noexcept {
    counter.store(counter.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
  }

  std::array<std::atomic<std::uint64_t>, HistogramSnapshot::kBuckets> buckets_{};
  std::atomic<std::uint64_t> recorded_{0};
  std::atomic<std::int64_t> sum_ns_{0};
  std::atomic<std::int64_t> max_ns_{0};
  std::atomic<std::int64_t> min_ns_{INT64_MAX};
};

}  // namespace antisway::rt
