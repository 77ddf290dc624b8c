#include "common/rt/histogram.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace antisway::rt {
namespace {

constexpr std::int64_t kFineWidth_ns = 1'000;
constexpr std::int64_t kMediumWidth_ns = 10'000;
constexpr std::int64_t kCoarseWidth_ns = 100'000;
constexpr std::int64_t kMediumFrom_ns = 1'000'000;
constexpr std::int64_t kCoarseFrom_ns = 10'000'000;

std::string format_us(std::int64_t ns) {
  char text[32];
  if (ns % 1000 == 0) {
    std::snprintf(text, sizeof text, "%lldus", static_cast<long long>(ns / 1000));
  } else {
    std::snprintf(text, sizeof text, "%.3fus", static_cast<double>(ns) / 1000.0);
  }
  return text;
}

}  // namespace

std::size_t HistogramSnapshot::bucket_of(std::int64_t value_ns) noexcept {
  const std::int64_t v = std::max<std::int64_t>(value_ns, 0);
  if (v < kMediumFrom_ns) return static_cast<std::size_t>(v / kFineWidth_ns);
  if (v < kCoarseFrom_ns) {
    return kFineBuckets + static_cast<std::size_t>((v - kMediumFrom_ns) / kMediumWidth_ns);
  }
  if (v < kOverflowFrom_ns) {
    return kFineBuckets + kMediumBuckets +
           static_cast<std::size_t>((v - kCoarseFrom_ns) / kCoarseWidth_ns);
  }
  return kOverflowBucket;
}

std::int64_t HistogramSnapshot::bucket_lower_ns(std::size_t bucket) noexcept {
  if (bucket < kFineBuckets) return static_cast<std::int64_t>(bucket) * kFineWidth_ns;
  bucket -= kFineBuckets;
  if (bucket < kMediumBuckets) {
    return kMediumFrom_ns + static_cast<std::int64_t>(bucket) * kMediumWidth_ns;
  }
  bucket -= kMediumBuckets;
  if (bucket < kCoarseBuckets) {
    return kCoarseFrom_ns + static_cast<std::int64_t>(bucket) * kCoarseWidth_ns;
  }
  return kOverflowFrom_ns;
}

std::int64_t HistogramSnapshot::bucket_upper_ns(std::size_t bucket) noexcept {
  if (bucket >= kOverflowBucket) return INT64_MAX;
  return bucket_lower_ns(bucket + 1);
}

std::uint64_t HistogramSnapshot::count() const noexcept {
  std::uint64_t n = 0;
  for (const std::uint64_t b : buckets_) n += b;
  return n;
}

double HistogramSnapshot::mean_ns() const noexcept {
  if (recorded_ == 0) return 0.0;
  return static_cast<double>(sum_ns_) / static_cast<double>(recorded_);
}

std::int64_t HistogramSnapshot::percentile_ns(double q) const noexcept {
  const std::uint64_t n = count();
  if (n == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  // Nearest rank, at least 1; the small epsilon keeps e.g. 0.99 * 1000 from rounding up to 991.
  const double exact_rank = q * static_cast<double>(n);
  std::uint64_t rank = static_cast<std::uint64_t>(std::ceil(exact_rank - 1e-9 * exact_rank));
  rank = std::clamp<std::uint64_t>(rank, 1, n);
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBuckets; ++b) {
    seen += buckets_[b];
    if (seen >= rank) return std::min(bucket_upper_ns(b), max_ns_);
  }
  return max_ns_;
}

std::string HistogramSnapshot::summary() const {
  const std::uint64_t n = count();
  std::string s = "n=" + std::to_string(n);
  if (n == 0) return s;
  s += " min=" + format_us(min_ns_);
  s += " p50=" + format_us(p50_ns());
  s += " p99=" + format_us(p99_ns());
  s += " p99.9=" + format_us(p999_ns());
  s += " max=" + format_us(max_ns_);
  char mean[48];
  std::snprintf(mean, sizeof mean, " mean=%.3fus", mean_ns() / 1000.0);
  s += mean;
  s += " overflow=" + std::to_string(buckets_[kOverflowBucket]);
  return s;
}

std::string HistogramSnapshot::buckets_text() const {
  std::string s;
  for (std::size_t b = 0; b < kBuckets; ++b) {
    if (buckets_[b] == 0) continue;
    s += "[" + format_us(bucket_lower_ns(b)) + ", ";
    s += (b == kOverflowBucket ? std::string("inf") : format_us(bucket_upper_ns(b)));
    s += "): " + std::to_string(buckets_[b]) + "\n";
  }
  return s;
}

void LatencyHistogram::record(std::int64_t value_ns) noexcept {
  const std::int64_t v = std::max<std::int64_t>(value_ns, 0);
  if (v > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(v, std::memory_order_relaxed);
  if (v < min_ns_.load(std::memory_order_relaxed)) min_ns_.store(v, std::memory_order_relaxed);
  sum_ns_.store(sum_ns_.load(std::memory_order_relaxed) + v, std::memory_order_relaxed);
  bump(recorded_, 1);
  // Release after max/min: a snapshot that sees this count also sees a max covering it.
  std::atomic<std::uint64_t>& bucket = buckets_[HistogramSnapshot::bucket_of(v)];
  bucket.store(bucket.load(std::memory_order_relaxed) + 1, std::memory_order_release);
}

HistogramSnapshot LatencyHistogram::snapshot() const noexcept {
  HistogramSnapshot s;
  snapshot_into(s);
  return s;
}

void LatencyHistogram::snapshot_into(HistogramSnapshot& out) const noexcept {
  for (std::size_t b = 0; b < HistogramSnapshot::kBuckets; ++b) {
    out.buckets_[b] = buckets_[b].load(std::memory_order_acquire);
  }
  out.recorded_ = recorded_.load(std::memory_order_relaxed);
  out.sum_ns_ = sum_ns_.load(std::memory_order_relaxed);
  out.max_ns_ = max_ns_.load(std::memory_order_relaxed);
  const std::int64_t min = min_ns_.load(std::memory_order_relaxed);
  out.min_ns_ = (min == INT64_MAX) ? 0 : min;
}

}  // namespace antisway::rt
