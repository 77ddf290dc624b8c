#include "control/hoisting_model.hpp"

#include <cmath>
#include <stdexcept>

namespace antisway::control {

LinearModel hoisting_model(const CraneParams& p, const RopeMotion& rope) {
  if (!(rope.length_m > 0.0) || !std::isfinite(rope.length_m) || !std::isfinite(rope.rate_mps) ||
      !std::isfinite(rope.accel_mps2)) {
    throw std::invalid_argument(
        "hoisting model: rope length must be positive and finite, rate and acceleration finite");
  }
  CraneParams at_length = p;
  at_length.rope_length_m = rope.length_m;
  LinearModel m = continuous_model(at_length);
  const double mc = p.cart_mass_kg;
  const double mp = p.payload_mass_kg;
  const double l = rope.length_m;
  const double g = p.gravity_mps2;
  // Written so that zero rate and acceleration reproduce continuous_model()'s rounding exactly.
  m.A(1, 2) = (g - rope.accel_mps2) * mp / mc;
  m.A(3, 2) = -(g * (mp + mc) - mp * rope.accel_mps2) / (l * mc);
  m.A(3, 3) -= 2.0 * rope.rate_mps / l;
  m.C(2) = rope.rate_mps;
  return m;
}

}  // namespace antisway::control
