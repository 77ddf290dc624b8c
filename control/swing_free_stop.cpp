#include "control/swing_free_stop.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace antisway::control {

SwingFreeStop min_swing_free_stop(double speed_mps, double accel_mps2, double wn_rad_s) {
  if (!(accel_mps2 > 0.0) || !(wn_rad_s > 0.0) || !std::isfinite(accel_mps2) ||
      !std::isfinite(wn_rad_s)) {
    throw std::invalid_argument("min_swing_free_stop: accel_mps2 and wn_rad_s must be > 0");
  }
  const double speed = std::abs(speed_mps);
  if (!(speed > 0.0)) return SwingFreeStop{};
  const double delta = wn_rad_s * speed / (2.0 * accel_mps2);
  const double period_s = 2.0 * std::numbers::pi / wn_rad_s;
  if (delta >= std::numbers::pi) {
    const double duration_s = period_s * std::ceil(speed / (accel_mps2 * period_s));
    return SwingFreeStop{duration_s, duration_s, duration_s, speed / duration_s};
  }
  // f(0) = -sin(delta) < 0 < f(pi / 2) = 2 + sin(delta): scan for the first sign change, then
  // bisect it (f may have more than one root in the interval; the first is the shortest stop).
  const auto f = [delta](double x) { return 2.0 * std::sin(x) - std::sin(2.0 * x + delta); };
  constexpr int kScan = 256;
  double lo = 0.0;
  double hi = 0.5 * std::numbers::pi;
  for (int i = 1; i <= kScan; ++i) {
    const double x = 0.5 * std::numbers::pi * i / kScan;
    if (f(x) >= 0.0) {
      hi = x;
      break;
    }
    lo = x;
  }
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  const double u_s = 0.5 * (lo + hi) / wn_rad_s;              // half the acceleration phase
  const double w_s = 2.0 * u_s + speed / (2.0 * accel_mps2);  // half the stop
  return SwingFreeStop{2.0 * w_s, w_s - u_s, w_s + u_s, accel_mps2};
}

double planned_stop_time_s(const StopTimeInput& in) {
  const double period_s = 2.0 * std::numbers::pi / in.wn_rad_s;
  // At least a fifth of the share is always the plan's: a cancelled force near the limit must
  // not make the stop endless.
  const double force_n = std::max(in.force_share * in.force_limit_n - std::abs(in.force_used_n),
                                  0.2 * in.force_share * in.force_limit_n);
  const double accel = force_n / in.total_mass_kg;
  return std::max(period_s / 3.0, min_swing_free_stop(in.speed_mps, accel, in.wn_rad_s).duration_s);
}

}  // namespace antisway::control
