#pragma once
// CONTRACT (written before the implementation; the implementer may extend, not break, it).

#include <vector>

namespace antisway::control {

// Zero-vibration input shaper: two impulses A1 = 1/(1+K), A2 = K/(1+K), K = exp(-zeta*pi/sqrt(1-zeta^2)),
// the second delayed by half the damped period. The delay line is sized at construction; update()
// does not allocate.
class ZvShaper {
 public:
  ZvShaper(double natural_frequency_rad_s, double damping_ratio, double period_s);
  double update(double input);
  void reset(double value);
  double delay_s() const;
  double first_amplitude() const;

 private:
  std::vector<double> line_;
  std::size_t head_ = 0;
  double a1_ = 1.0, a2_ = 0.0;
  double period_s_;
};

}  // namespace antisway::control
