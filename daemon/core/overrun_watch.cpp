#include "daemon/core/overrun_watch.hpp"

#include <cmath>
#include <stdexcept>

namespace antisway::core {

OverrunWatch::OverrunWatch(int count, double window_s)
    : times_(count > 0 ? static_cast<std::size_t>(count) : 0, 0),
      window_ns_(static_cast<std::int64_t>(std::llround(window_s * 1e9))) {
  if (!(window_s > 0.0) || !std::isfinite(window_s)) {
    throw std::invalid_argument("overrun window must be > 0 s");
  }
}

bool OverrunWatch::note(std::int64_t now_ns) {
  const std::size_t n = times_.size();
  const std::uint64_t index = overruns_++;
  if (n == 0 || tripped_) return false;
  times_[index % n] = now_ns;
  if (index + 1 < n) return false;
  // After the write, the next slot holds the oldest of the last n overruns.
  const std::int64_t oldest = times_[(index + 1) % n];
  if (now_ns - oldest > window_ns_) return false;
  tripped_ = true;
  return true;
}

}  // namespace antisway::core
