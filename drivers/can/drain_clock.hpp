#pragma once
// The clock readings a socket's drain converts its frames' receive stamps with.
//
// Reading both clocks costs ~10 us in the test VM (hpet), so they are read once per drain and
// the sample is kept for the drain's further frames (RealtimeToMonotonic, rx_clock.hpp, does the
// conversion and the step check). A drain ends when the queue is found empty. A reader may stop
// before that (the SDO client during commissioning returns on its answer), so the kept sample can
// be seconds old when the next drain starts; converted with it, every frame received since would
// be "after the drain" and clamped to the old sample's time, i.e. dated seconds too early. That
// was antiswayd's "drive heartbeat lost" on its first tick in the test VM: 2.1 s between the end
// of commissioning and the first tick, every waiting heartbeat dated at the end of commissioning,
// the consumer's 2 s timeout passed. So the sample is read again whenever a frame's stamp is later
// than the sample's realtime reading: the frame arrived after the sample was taken, which never
// happens within a drain whose sample is current except for frames arriving during the drain.
// Frames stamped before the sample keep it (its offset is at most as old as they are). The price:
// after a reader stopped early, a backward step of the wall clock larger than the time since its
// sample makes the frames received after the step look older than the kept sample, so they are
// converted with the offset from before the step (dated the step too early, at worst a stale
// fault) and the step is seen at the empty queue, as for a step during a drain (rx_clock.hpp).
//
// No allocation; the clock reader is an interface so the rule can be tested with hand numbers.

#include <cstdint>

#include "drivers/can/rx_clock.hpp"

namespace antisway::drivers {

class ClockReader {
 public:
  virtual ~ClockReader() = default;
  virtual ClockSample read() noexcept = 0;
};

// clock_sample() (rx_clock.hpp): CLOCK_MONOTONIC and CLOCK_REALTIME.
ClockReader& system_clock_reader() noexcept;

class DrainClock {
 public:
  explicit DrainClock(ClockReader& clocks = system_clock_reader(),
                      const RealtimeToMonotonic::Config& config = {})
      : clocks_(clocks), rx_(config) {}

  // A drained frame's realtime stamp (ns since the epoch; 0: none): its receive time on
  // CLOCK_MONOTONIC (RealtimeToMonotonic::to_monotonic).
  std::int64_t frame(std::int64_t realtime_stamp_ns) noexcept;
  // The socket's queue was found empty: the drain is over.
  void queue_empty() noexcept;

  const RealtimeToMonotonic& converter() const noexcept { return rx_; }
  // Clock samples read (for the cost: one per drain plus one per empty queue, normally).
  std::uint64_t samples() const noexcept { return samples_; }

 private:
  ClockSample read() noexcept {
    ++samples_;
    return clocks_.read();
  }

  ClockReader& clocks_;
  RealtimeToMonotonic rx_;
  bool sampled_ = false;  // sample_ read for the frames since the last empty queue
  ClockSample sample_{};
  std::uint64_t samples_ = 0;
};

}  // namespace antisway::drivers
