#pragma once
// How old the feedback a tick works with is, by the frames' receive stamps (SocketCAN: the kernel's
// receive time on the loop's CLOCK_MONOTONIC, drivers/can/rx_clock.hpp). The staleness checks
// (drive statusword age, inclinometer and button timeouts, heartbeats) already take these times;
// this is the age the estimator's fixed delay does not know about: the estimator assumes the
// inclinometer's sample is theta_delay_steps periods behind the present when it is read, i.e.
// that it was received within the period before the tick. A sample received k whole periods
// before the tick (a loop woken late, a slow drain, a sensor's late PDO) is k periods older than
// that, and correcting with it as if it were fresh pulls the estimate towards the past.
//
// Per tick, with the tick's time: the drive's TPDO1 / TPDO2 and the inclinometer's ages (ns; 0
// before the first frame, and a stamp after the tick's time, a frame received while the tick ran,
// is age 0), the inclinometer's extra delay in whole periods beyond the one the estimator
// assumes, and the worst of each since construction. Pure: no clock, no allocation.
//
// Hook (daemon/core/rt_cycle.cpp, tick(), after `theta` is read): ages_.update(now_ns, fb, theta);
// its numbers belong in the loop statistics beside the overruns; the estimator may use
// theta_extra_periods() as additional delay once control/state_estimator takes a per-sample one.

#include <cstdint>

#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"

namespace antisway::core {

class FeedbackAges {
 public:
  // Throws std::invalid_argument for a period <= 0.
  explicit FeedbackAges(std::int64_t period_ns);

  void update(std::int64_t now_ns, const drivers::DriveFeedback& drive,
              const drivers::InclinometerReading& theta);

  std::int64_t drive_status_age_ns() const { return status_age_ns_; }
  std::int64_t drive_position_age_ns() const { return position_age_ns_; }
  std::int64_t theta_age_ns() const { return theta_age_ns_; }
  // Whole periods the inclinometer's sample is older than "received within the last period".
  std::int64_t theta_extra_periods() const { return theta_extra_periods_; }

  std::int64_t max_drive_status_age_ns() const { return max_status_age_ns_; }
  std::int64_t max_drive_position_age_ns() const { return max_position_age_ns_; }
  std::int64_t max_theta_extra_periods() const { return max_theta_extra_periods_; }
  // Ticks on which a new inclinometer sample (one not seen on an earlier tick) was late by at
  // least one period.
  std::uint64_t late_theta_samples() const { return late_theta_samples_; }

 private:
  std::int64_t period_ns_;
  std::int64_t status_age_ns_ = 0, position_age_ns_ = 0, theta_age_ns_ = 0;
  std::int64_t theta_extra_periods_ = 0;
  std::int64_t max_status_age_ns_ = 0, max_position_age_ns_ = 0, max_theta_extra_periods_ = 0;
  std::uint64_t last_theta_time_ns_ = 0;
  std::uint64_t late_theta_samples_ = 0;
};

}  // namespace antisway::core
