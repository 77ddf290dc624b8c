#pragma once
// The payload's horizontal velocity, the one formula for the true plant (tools/sim), the daemon's
// trace and anything else that reports it: the payload hangs at x + l sin(theta), so its
// velocity is x' + l cos(theta) theta'. The linear model's output C x = x' + l theta' is its
// small-angle form.

#include <cmath>

namespace antisway::control {

inline double payload_velocity_mps(double cart_vel_mps, double rope_length_m, double theta_rad,
                                   double theta_dot_rad_s) {
  return cart_vel_mps + rope_length_m * std::cos(theta_rad) * theta_dot_rad_s;
}

}  // namespace antisway::control
