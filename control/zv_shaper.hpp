// Zero-vibration (ZV) input shaper: the operator reference convolved with two impulses that
// cancel one damped pendulum mode.
// Contract: rad/s, s; update() once per period on the RT thread; the delay line is sized at
// construction (max_delay_s leaves room for retune()), so update() and retune() do not allocate;
// no I/O, threads or clocks.
#pragma once

#include <cstddef>
#include <vector>

namespace antisway::control {

// Half the damped period, pi / (wn sqrt(1 - zeta^2)): the second impulse's delay (unrounded).
double zv_delay_s(double natural_frequency_rad_s, double damping_ratio);

// Zero-vibration input shaper: two impulses A1 = 1/(1+K), A2 = K/(1+K), K =
// exp(-zeta*pi/sqrt(1-zeta^2)), the second delayed by half the damped period. The delay line is
// sized at construction; update() does not allocate.
//
// The delay pi / (wn sqrt(1 - zeta^2)) is rounded to the nearest whole number of periods (at least
// one), so the second impulse is off by at most period_s / 2; the residual vibration this leaves is
// at most about A2 * wd * period_s / 2 of the unshaped one (0.07 % for the paper's crane at 1 ms).
// delay_s() is the rounded delay that is applied, exact_delay_s() the theoretical one. Throws
// std::invalid_argument for wn <= 0, zeta outside [0, 1), period_s <= 0 (or non-finite).
class ZvShaper {
 public:
  // max_delay_s: room for retune() to a slower mode without allocating (at least the delay of
  // this mode).
  ZvShaper(double natural_frequency_rad_s, double damping_ratio, double period_s,
           double max_delay_s = 0.0);
  double update(double input);
  void reset(double value);  // as if `value` had been the input forever
  // The shaper of another mode (a rope found longer or shorter), restarted as if `value` had
  // been its input forever: call it while the input is steady. No allocation; false (and
  // nothing changed) when the new delay does not fit in max_delay_s or an argument is invalid.
  bool retune(double natural_frequency_rad_s, double damping_ratio, double value);
  // The shaper of another mode while the input goes on (a rope being hoisted): the second
  // impulse is read that much further back in the history kept, without a restart. A delay
  // that changes by a fraction of a period per update (a hoist's pace) shapes as the mode of
  // the moment. No allocation. false and nothing changed for an invalid argument; false with the
  // longest delay the room holds when the new one does not fit in max_delay_s.
  bool follow(double natural_frequency_rad_s, double damping_ratio);
  double delay_s() const;
  double first_amplitude() const;
  double second_amplitude() const { return a2_; }
  std::size_t delay_samples() const { return length_; }
  double exact_delay_s() const { return exact_delay_s_; }

 private:
  void set_mode(double natural_frequency_rad_s, double damping_ratio);

  // The last line_.size() inputs (room for the longest delay), the next one written at head_;
  // the second impulse reads the one length_ updates back.
  std::vector<double> line_;
  std::size_t length_ = 0;
  std::size_t head_ = 0;
  double a1_ = 1.0, a2_ = 0.0;
  double period_s_;
  double exact_delay_s_ = 0.0;
};

}  // namespace antisway::control
