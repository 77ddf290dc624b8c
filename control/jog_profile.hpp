// A jog's motion: a trapezoidal velocity profile over time (accelerate, cruise, brake) that covers
// a given distance at a given speed, and the sway a linear pendulum hanging from a cart that
// follows it would show.
// Contract: SI units; the profile is a function of the time since the jog began, so that what the
// drive is told does not depend on any measurement (a wrong encoder sign cannot lengthen or
// reverse it). The expected sway is the small-angle pendulum l theta'' + g theta = -a(t), the
// model's sign convention (a cart accelerating towards +x leaves the payload behind: theta < 0).
// Pure and allocation-free.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace antisway::control {

struct JogProfilePoint {
  double velocity_mps = 0.0;  // magnitude (the direction is the jog's)
  double accel_mps2 = 0.0;    // of the magnitude: > 0 speeding up, < 0 braking
  double distance_m = 0.0;    // covered so far
};

class JogProfile {
 public:
  // Throws std::invalid_argument unless speed, distance and acceleration are positive and finite.
  JogProfile(double speed_mps, double distance_m, double accel_mps2)
      : accel_mps2_(accel_mps2), distance_m_(distance_m) {
    if (!(speed_mps > 0.0) || !(distance_m > 0.0) || !(accel_mps2 > 0.0) ||
        !std::isfinite(speed_mps) || !std::isfinite(distance_m) || !std::isfinite(accel_mps2)) {
      throw std::invalid_argument("jog profile: speed, distance and acceleration must be > 0");
    }
    // A distance shorter than accelerating to the speed and braking again: a triangle.
    peak_mps_ = std::min(speed_mps, std::sqrt(distance_m * accel_mps2));
    ramp_s_ = peak_mps_ / accel_mps2;
    cruise_s_ = std::max(0.0, distance_m / peak_mps_ - ramp_s_);
  }

  double peak_velocity_mps() const { return peak_mps_; }
  double ramp_s() const { return ramp_s_; }
  double cruise_s() const { return cruise_s_; }
  double duration_s() const { return 2.0 * ramp_s_ + cruise_s_; }
  double distance_m() const { return distance_m_; }

  JogProfilePoint at(double t_s) const {
    JogProfilePoint p;
    const double t = std::clamp(t_s, 0.0, duration_s());
    const double brake_start_s = ramp_s_ + cruise_s_;
    const double ramp_distance_m = 0.5 * peak_mps_ * ramp_s_;
    if (t < ramp_s_) {
      p.velocity_mps = accel_mps2_ * t;
      p.accel_mps2 = t_s >= 0.0 ? accel_mps2_ : 0.0;
      p.distance_m = 0.5 * accel_mps2_ * t * t;
    } else if (t < brake_start_s) {
      p.velocity_mps = peak_mps_;
      p.distance_m = ramp_distance_m + peak_mps_ * (t - ramp_s_);
    } else {
      const double tb = t - brake_start_s;
      p.velocity_mps = std::max(0.0, peak_mps_ - accel_mps2_ * tb);
      p.accel_mps2 = t_s < duration_s() ? -accel_mps2_ : 0.0;
      p.distance_m =
          ramp_distance_m + peak_mps_ * cruise_s_ + peak_mps_ * tb - 0.5 * accel_mps2_ * tb * tb;
    }
    return p;
  }

  // The largest sway the ramp up leaves on a pendulum of angular frequency omega (rad/s, at rest
  // before): a constant acceleration a for a time T swings it by (a/g)(1 - cos omega t) about
  // -a/g, which leaves an amplitude (a/g) 2 |sin(omega T / 2)| once the ramp ends.
  double sway_amplitude_after_ramp_rad(double omega_rad_s, double gravity_mps2) const {
    return accel_mps2_ / gravity_mps2 * 2.0 * std::abs(std::sin(0.5 * omega_rad_s * ramp_s_));
  }

 private:
  double accel_mps2_;
  double distance_m_;
  double peak_mps_ = 0.0;
  double ramp_s_ = 0.0;
  double cruise_s_ = 0.0;
};

}  // namespace antisway::control
