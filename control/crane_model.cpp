#include "control/crane_model.hpp"

#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace antisway::control {

// Equation (1) is M * (x'', th'') = (u - Cc x', -(Cp/l) th' - mp g th) with
// M = [[mp + mc, mp l], [mp, mp l]], det M = mc mp l. Inverting M by hand gives the rows below;
// A(2,4) = Cp / (l mc), not the Cp / mc printed in (3).
LinearModel continuous_model(const CraneParams& p) {
  const double mc = p.cart_mass_kg;
  const double mp = p.payload_mass_kg;
  const double l = p.rope_length_m;
  const double cc = p.cart_viscous_friction_ns_per_m;
  const double cp = p.rope_damping_nms_per_rad;
  const double g = p.gravity_mps2;
  if (!(mc > 0.0) || !(mp > 0.0) || !(l > 0.0) || !(cc >= 0.0) || !(cp >= 0.0) || !(g > 0.0)) {
    throw std::invalid_argument(
        "crane model: masses, rope length and gravity must be positive, frictions non-negative");
  }
  LinearModel m;
  m.A << 0, 1, 0, 0,                            //
      0, -cc / mc, g * mp / mc, cp / (l * mc),  //
      0, 0, 0, 1,                               //
      0, cc / (l * mc), -g * (mp + mc) / (l * mc), -cp * (mp + mc) / (l * l * mp * mc);
  m.B << 0, 1.0 / mc, 0, -1.0 / (l * mc);
  m.C << 0, 1, 0, l;
  return m;
}

DiscreteModel discretize_zoh(const LinearModel& m, double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw std::invalid_argument("discretize_zoh: period must be positive and finite");
  }
  // exp([[A, B], [0, 0]] T) = [[Ad, Bd], [0, 1]].
  Eigen::Matrix<double, 5, 5> aug = Eigen::Matrix<double, 5, 5>::Zero();
  aug.topLeftCorner<4, 4>() = m.A * period_s;
  aug.topRightCorner<4, 1>() = m.B * period_s;
  const Eigen::Matrix<double, 5, 5> e = aug.exp();
  DiscreteModel d;
  d.Ad = e.topLeftCorner<4, 4>();
  d.Bd = e.topRightCorner<4, 1>();
  d.C = m.C;
  d.period_s = period_s;
  return d;
}

}  // namespace antisway::control
