// The crane's linear model with a moving rope: today's continuous_model() linearised about the
// current rope length, rate and acceleration (the hoist's design note, issue 15).
// Contract: SI units, the state of crane_model.hpp; the rope's motion is a known input, not a
// state. Pure functions on fixed-size Eigen types: no allocation.
#pragma once

#include "control/crane_model.hpp"
#include "control/crane_params.hpp"

namespace antisway::control {

// The rope as the hoist reports it. rate_mps > 0 pays the rope out (lowers the payload), as in
// tools/sim/hoisting_crane.
struct RopeMotion {
  double length_m = 0.0;
  double rate_mps = 0.0;
  double accel_mps2 = 0.0;
};

// Linearising the cart and sway equations of tools/sim/hoisting_crane.hpp in theta with l, l' and
// l'' known (their products with theta are kept: the rope's motion is not small) gives
//   mc x'' = u - Cc x' + (Cp / l) th' + mp (g - l'') th
//   l th'' = -x'' - g th - (2 l' + Cp / (mp l)) th'
// i.e. continuous_model(p) at l with three entries changed:
//   A(1,2) = (g - l'') mp / mc,  A(3,2) = -(g (mp + mc) - mp l'') / (l mc),  A(3,3) -= 2 l' / l.
// The output is the payload's horizontal velocity d/dt (x + l th) = x' + l' th + l th', so C(2) =
// l'. With l' = l'' = 0 every entry is bit-for-bit continuous_model(p) at l. Throws
// std::invalid_argument for a non-positive or non-finite length or a non-finite rate or
// acceleration (and for what continuous_model() rejects).
LinearModel hoisting_model(const CraneParams& p, const RopeMotion& rope);

}  // namespace antisway::control
