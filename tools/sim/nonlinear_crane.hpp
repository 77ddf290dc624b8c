#pragma once
// CONTRACT (written before the implementation; the implementer may extend, not break, it).

#include "control/crane_params.hpp"

namespace antisway::sim {

struct PlantParams {
  control::CraneParams crane;          // the plant's own values (they differ from the controller's)
  double coulomb_static_n = 0.0;       // break-away friction
  double coulomb_sliding_n = 0.0;      // sliding friction
  double stick_velocity_mps = 1e-4;    // below this the cart is considered at rest
  double max_substep_s = 1e-4;         // RK4 sub-step limit
};

struct PlantState {
  double cart_pos_m = 0.0;
  double cart_vel_mps = 0.0;
  double theta_rad = 0.0;
  double theta_dot_rad_s = 0.0;
  bool stuck = true;  // cart held by static friction
};

// Nonlinear pendulum on a cart from Lagrange's equations (massless rope):
//   (mc+mp) x'' + mp l (th'' cos th - th'^2 sin th) + Cc x' + F_coulomb = u + d
//   mp l x'' cos th + mp l^2 th'' + Cp th' + mp g l sin th = 0
// with stick-slip Coulomb friction, integrated by RK4 with sub-steps <= max_substep_s.
class NonlinearCrane {
 public:
  explicit NonlinearCrane(const PlantParams& p);
  void reset(const PlantState& s);
  // Advances by dt_s with the drive force u and the external force d held constant.
  void step(double force_n, double disturbance_n, double dt_s);
  const PlantState& state() const { return s_; }
  double payload_velocity_mps() const;
  double energy_j() const;  // kinetic + potential (zero at rest, hanging)
  const PlantParams& params() const { return p_; }

 private:
  PlantParams p_;
  PlantState s_;
};

}  // namespace antisway::sim
