#include "drivers/can/rx_clock.hpp"

#include <time.h>

#include <cstdlib>

namespace antisway::drivers {

namespace {

std::int64_t read_ns(clockid_t clock) noexcept {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

ClockSample clock_sample() noexcept {
  ClockSample s;
  for (int attempt = 0; attempt < 2; ++attempt) {
    const std::int64_t before = read_ns(CLOCK_MONOTONIC);
    s.realtime_ns = read_ns(CLOCK_REALTIME);
    const std::int64_t after = read_ns(CLOCK_MONOTONIC);
    s.monotonic_ns = before + (after - before) / 2;
    if (after - before <= 20'000) break;
  }
  return s;
}

void RealtimeToMonotonic::observe(const ClockSample& now) noexcept {
  const std::int64_t offset = now.realtime_ns - now.monotonic_ns;
  if (have_offset_) {
    const double since_s = static_cast<double>(now.monotonic_ns - offset_at_ns_) * 1e-9;
    const double allowed_ns =
        static_cast<double>(config_.step_tolerance_ns) + config_.max_slew * since_s * 1e9;
    if (static_cast<double>(std::llabs(offset - offset_ns_)) > allowed_ns) {
      ++steps_;
      distrust_ = true;
    }
  }
  have_offset_ = true;
  offset_ns_ = offset;
  offset_at_ns_ = now.monotonic_ns;
}

std::int64_t RealtimeToMonotonic::to_monotonic(std::int64_t realtime_stamp_ns,
                                               const ClockSample& now) noexcept {
  observe(now);
  if (realtime_stamp_ns == 0 || distrust_) {
    ++drain_stamped_;
    return now.monotonic_ns;
  }
  const std::int64_t received = realtime_stamp_ns - offset_ns_;
  if (received > now.monotonic_ns) {
    ++clamped_;
    return now.monotonic_ns;
  }
  return received;
}

}  // namespace antisway::drivers
