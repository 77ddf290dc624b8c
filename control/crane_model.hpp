// The crane's linear model: equation (1) linearised (x' = A x + B u) and its zero-order-hold
// discretisation.
// Contract: SI units; state x = (cart position m, cart velocity m/s, sway rad, sway rate rad/s),
// input u the force on the cart (N). Pure functions on fixed-size Eigen types: no allocation.
#pragma once

#include <Eigen/Dense>

#include "control/crane_params.hpp"

namespace antisway::control {

using State = Eigen::Vector4d;

// Continuous linear model x' = A x + B u, y = C x (payload velocity), derived from equation (1).
struct LinearModel {
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  Eigen::RowVector4d C;
};

// Zero-order-hold discretisation x[k+1] = Ad x[k] + Bd u[k].
struct DiscreteModel {
  Eigen::Matrix4d Ad;
  Eigen::Vector4d Bd;
  Eigen::RowVector4d C;
  double period_s = 0.0;
};

LinearModel continuous_model(const CraneParams& p);
DiscreteModel discretize_zoh(const LinearModel& m, double period_s);

}  // namespace antisway::control
