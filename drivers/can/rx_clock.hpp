#pragma once
// The kernel's receive time of a frame on the loop's clock.
//
// Why a conversion: the daemon's loop runs on CLOCK_MONOTONIC (it must not jump when NTP or an
// operator sets the wall clock), but a socket's receive stamps (SO_TIMESTAMPNS, and the software
// stamps of SO_TIMESTAMPING) are CLOCK_REALTIME: the kernel takes ktime_get_real() when the frame
// enters the socket. CLOCK_REALTIME = CLOCK_MONOTONIC + offset, so the monotonic receive time is
// stamp - offset, with the offset read (both clocks) when the frame is drained. That is exact
// as long as the offset did not change between receive and drain. It changes in two ways:
//  - slewing (NTP's adjtime, at most 500 ppm): the error is at most 5e-4 of the frame's age, 0.5
//    us for a frame 1 ms old; ignored;
//  - a step (settimeofday, clock_settime, an NTP step, chrony's makestep): a frame received
//    before the step and drained after it would be shifted by the whole step, a fresh frame
//    taken for seconds old (a needless stale fault) or an old one taken for new (a stale value
//    believed). So every drained frame's offset is compared with the previous one; a change by
//    more than step_tolerance_ns + 500 ppm of the monotonic time between them is a step. From
//    then until the socket's queue is found empty (the frames that may predate the step), frames
//    get the drain time instead, which is what the loop used before kernel stamps: never older
//    than the truth by more than the drain's lateness, and counted in steps() / drain_stamped().
// A stamp after the drain (a backward step below the tolerance, the two clock reads split by
// preemption, or a frame that arrived while the drain ran after its clocks were read) is clamped
// to the drain time and counted in clamped().
//
// SocketCanBus reads the clocks once per drain (at its first frame, again for a frame stamped
// after that reading) and once when the queue is empty, not per frame (drain_clock.hpp). The
// price: a step during the drain itself (microseconds) is seen only at its end, too late for a
// frame that arrived after the step within that same drain.
//
// Pure: the caller reads the clocks (clock_sample() below) and says when the queue is empty; no
// allocation, so it runs on the RT thread.

#include <cstdint>

namespace antisway::drivers {

struct ClockSample {
  std::int64_t monotonic_ns = 0;
  std::int64_t realtime_ns = 0;
};

// Reads CLOCK_MONOTONIC, CLOCK_REALTIME, CLOCK_MONOTONIC and pairs the realtime reading with the
// two monotonic ones' midpoint; read once more when they were more than 20 us apart (preempted),
// so the offset's own error stays far below the step tolerance.
ClockSample clock_sample() noexcept;

class RealtimeToMonotonic {
 public:
  struct Config {
    // The offset may move by this much between two frames without being called a step: the
    // clock reads' own jitter under load (tens of us), far below any step worth handling.
    std::int64_t step_tolerance_ns = 1'000'000;
    double max_slew = 500e-6;  // NTP's largest slew rate (adjtimex: 500 ppm)
  };

  RealtimeToMonotonic() = default;
  explicit RealtimeToMonotonic(const Config& config) : config_(config) {}

  // A frame's realtime stamp (ns since the epoch; 0: none) drained at `now`. Returns its receive
  // time on CLOCK_MONOTONIC (ns), never after now.monotonic_ns; now.monotonic_ns when the stamp is
  // missing or cannot be trusted (see above), counted in drain_stamped().
  std::int64_t to_monotonic(std::int64_t realtime_stamp_ns, const ClockSample& now) noexcept;
  // The socket's queue was found empty at `now`: the offset is checked for a step as for a frame
  // (so that, polled every tick, a step is seen within a tick even on a silent bus), and frames
  // from here on were received after any step seen.
  void queue_empty(const ClockSample& now) noexcept {
    observe(now);
    distrust_ = false;
  }

  std::uint64_t steps() const noexcept { return steps_; }
  std::uint64_t drain_stamped() const noexcept { return drain_stamped_; }
  std::uint64_t clamped() const noexcept { return clamped_; }
  // The offset CLOCK_REALTIME - CLOCK_MONOTONIC of the last frame (ns).
  std::int64_t offset_ns() const noexcept { return offset_ns_; }

 private:
  void observe(const ClockSample& now) noexcept;

  Config config_{};
  bool have_offset_ = false;
  bool distrust_ = false;
  std::int64_t offset_ns_ = 0;
  std::int64_t offset_at_ns_ = 0;  // the monotonic time of that offset
  std::uint64_t steps_ = 0, drain_stamped_ = 0, clamped_ = 0;
};

}  // namespace antisway::drivers
