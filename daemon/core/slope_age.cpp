#include "daemon/core/slope_age.hpp"

#include <stdexcept>
#include <string>

namespace antisway::core {

SlopeAge::SlopeAge(int max_age) {
  if (max_age < 0) {
    throw std::invalid_argument("SlopeAge: max_age must be >= 0, got " + std::to_string(max_age));
  }
  times_ns_.assign(static_cast<std::size_t>(max_age) + 1, 0);
}

void SlopeAge::sync_sent(std::int64_t time_ns) {
  times_ns_[next_] = time_ns;
  next_ = (next_ + 1) % times_ns_.size();
  if (count_ < times_ns_.size()) ++count_;
}

int SlopeAge::age(std::uint64_t received_ns) const {
  const auto received = static_cast<std::int64_t>(received_ns);
  const std::size_t n = times_ns_.size();
  int later = 0;
  // Newest first: the SYNCs sent after the slope came.
  for (std::size_t k = 0; k < count_; ++k) {
    const std::int64_t sent = times_ns_[(next_ + n - 1 - k) % n];
    if (sent <= received) return later;
    ++later;
  }
  // Every SYNC remembered went out after it: max_age + 1 once the ring is full (older than it).
  return later;
}

}  // namespace antisway::core
