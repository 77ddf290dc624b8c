// The payload's sway mode under a stiff cart velocity loop: natural frequency and damping ratio.
// Contract: rad/s and a ratio, from CraneParams; a pure function, no allocation.
#pragma once

#include "control/crane_params.hpp"

namespace antisway::control {

// The sway mode of the payload when the cart follows a velocity command (the cart's own dynamics
// are taken away by a stiff velocity loop): from the second row of equation (1),
//   mp l^2 th'' + Cp th' + mp g l th = -mp l x''
// so wn = sqrt(g / l) and zeta = Cp / (2 mp l^2 wn).
struct PendulumMode {
  double natural_frequency_rad_s = 0.0;
  double damping_ratio = 0.0;
};

// Throws std::invalid_argument naming the field if rope length, payload mass or gravity is not
// positive or the rope damping is negative.
PendulumMode pendulum_mode(const CraneParams& params);

}  // namespace antisway::control
