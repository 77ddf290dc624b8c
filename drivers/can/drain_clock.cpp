#include "drivers/can/drain_clock.hpp"

namespace antisway::drivers {

namespace {

class SystemClockReader final : public ClockReader {
 public:
  ClockSample read() noexcept override { return clock_sample(); }
};

}  // namespace

ClockReader& system_clock_reader() noexcept {
  static SystemClockReader reader;
  return reader;
}

std::int64_t DrainClock::frame(std::int64_t realtime_stamp_ns) noexcept {
  // A stamp after the sample's realtime reading: the frame arrived after the sample was read,
  // which is either during this drain or, if a reader stopped before the queue was empty, after
  // a drain long over; both need the clocks now.
  if (!sampled_ || realtime_stamp_ns > sample_.realtime_ns) {
    sample_ = read();
    sampled_ = true;
  }
  return rx_.to_monotonic(realtime_stamp_ns, sample_);
}

void DrainClock::queue_empty() noexcept {
  rx_.queue_empty(read());
  sampled_ = false;
}

}  // namespace antisway::drivers
