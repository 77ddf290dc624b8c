#pragma once
// Which SYNC the inclinometer's newest slope answers, by its receive stamp: the estimator's age of
// the reading. The sensor answers each SYNC (TPDO1, transmission type 1), so a slope received after
// the last SYNC went out answers that one (age 0: only the sensor's own delay,
// estimator.theta_delay_steps, behind the present); one received before it answers an earlier
// SYNC, one period older per SYNC sent since. That is a slope drained a tick late: it reached the
// socket after the loop had read it, or the loop read the drive's answers and not yet the
// sensor's.
//
// Why SYNC send times and not the tick's own time: a tick woken late finds the answers to the last
// SYNC as old as its lateness, and they still answer the last SYNC. Rounding the age from the
// tick's time called those a period old at a wake-up latency past half a period, and the filter
// then compared a fresh reading with the state a period before it.
//
// What it cannot see: a sensor that answers later than a period after its SYNC has its answer
// received after the next SYNC, and it looks like an answer to that one. That is a constant lag,
// indistinguishable from more internal delay: commission theta_delay_steps to the measured delay.
//
// The stamps are on the loop's clock (drivers/can/rx_clock.hpp); a SYNC's time is the tick's
// time when it was sent (a few microseconds before the frame left: a slope received in between is
// counted as an answer to the new SYNC). Pure: no clock; the ring is sized at construction.

#include <cstdint>
#include <vector>

namespace antisway::core {

class SlopeAge {
 public:
  // Remembers the last max_age + 1 SYNCs. Throws std::invalid_argument for max_age < 0.
  explicit SlopeAge(int max_age);

  void sync_sent(std::int64_t time_ns);
  // SYNCs sent strictly after received_ns among those remembered: 0 for an answer to the last
  // SYNC, max_age + 1 for one older than the ring (not to be used).
  int age(std::uint64_t received_ns) const;
  int max_age() const { return static_cast<int>(times_ns_.size()) - 1; }

 private:
  std::vector<std::int64_t> times_ns_;  // ring, newest at next_ - 1
  std::size_t next_ = 0;
  std::size_t count_ = 0;  // SYNCs remembered so far (up to the ring's size)
};

}  // namespace antisway::core
