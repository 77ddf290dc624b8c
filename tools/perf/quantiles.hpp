#pragma once
// Order statistics of timing samples for the perf tools (tools/perf/*.cpp).

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <vector>

namespace antisway::perf {

struct Quantiles {
  std::size_t count = 0;
  double min = 0, median = 0, p99 = 0, p999 = 0, max = 0;
};

// Nearest-rank quantile of a sorted sample: the smallest value with at least q of the sample at
// or below it, so p99.9 of 12 500 solves is the 13th largest, a value that was really measured.
inline double nearest_rank(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double rank = q * static_cast<double>(sorted.size());
  std::size_t i = static_cast<std::size_t>(rank);
  if (static_cast<double>(i) == rank && i > 0) --i;  // exact rank: that element (1-based)
  return sorted[std::min(i, sorted.size() - 1)];
}

inline Quantiles quantiles(std::vector<double> samples) {
  Quantiles q;
  if (samples.empty()) return q;
  std::sort(samples.begin(), samples.end());
  q.count = samples.size();
  q.min = samples.front();
  q.median = nearest_rank(samples, 0.5);
  q.p99 = nearest_rank(samples, 0.99);
  q.p999 = nearest_rank(samples, 0.999);
  q.max = samples.back();
  return q;
}

inline double median_of(std::vector<double> samples) {
  return quantiles(std::move(samples)).median;
}

// The smallest interval steady_clock reports between two back-to-back reads: what every timed
// sample includes on top of the work.
inline double clock_overhead_us() {
  double best = 1e9;
  for (int i = 0; i < 10000; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  return best;
}

}  // namespace antisway::perf
