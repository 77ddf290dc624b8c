#include "control/rope_shaper.hpp"

#include <algorithm>
#include <cmath>

#include "control/pendulum_mode.hpp"

namespace antisway::control {

ZvShaper make_rope_shaper(const CraneParams& model, double period_s, double longest_rope_m) {
  const PendulumMode m = pendulum_mode(model);
  CraneParams longest = model;
  longest.rope_length_m = std::max(model.rope_length_m * kShaperRopeRoomFactor,
                                   std::isfinite(longest_rope_m) ? longest_rope_m : 0.0);
  const PendulumMode slowest = pendulum_mode(longest);
  const double max_delay_s = zv_delay_s(slowest.natural_frequency_rad_s, slowest.damping_ratio);
  return ZvShaper(m.natural_frequency_rad_s, m.damping_ratio, period_s, 1.01 * max_delay_s);
}

bool follow_rope(ZvShaper& shaper, const CraneParams& model, double rope_length_m) {
  if (!std::isfinite(rope_length_m) || rope_length_m <= 0.0) return false;
  // The model's other parameters were checked when the shaper was made, so this cannot throw.
  CraneParams now = model;
  now.rope_length_m = rope_length_m;
  const PendulumMode m = pendulum_mode(now);
  return shaper.follow(m.natural_frequency_rad_s, m.damping_ratio);
}

}  // namespace antisway::control
