// The OCP (7)-(9) condensed into a dense QP over the force moves, and its per-step data.
// Contract: SI units, forces scaled to kN inside the QP (kForceScaleN); construction allocates
// (start-up, or the MPC thread when the rope changes); update() allocates nothing when the
// vectors have the right sizes. No I/O, threads or clocks.
#pragma once

#include <Eigen/Dense>

#include "control/crane_model.hpp"
#include "control/crane_params.hpp"
#include "control/qp_solver.hpp"

namespace antisway::control {

// What the OCP (7)-(9) depends on apart from the state and the reference.
struct OcpSettings {
  int prediction_horizon = 30;       // N_P
  int control_horizon = 5;           // N_C
  double weight_sway_rate = 5.0e-4;  // lambda_1
  double weight_force = 3.0e-6;      // lambda_u
  // Beyond the paper (0 = cost (7) exactly): a weight on the sway angle itself, so that the plan
  // brings the load to hang still rather than only slowing its swing.
  double weight_sway_angle = 0.0;  // lambda_theta, on theta(k+i)^2 [1/rad^2 in (m/s)^2 units]
  // Beyond the paper (0 = none): a penalty at prediction step terminal_step (1..N_P) on the cart
  // velocity and the load's swing written as payload speeds (l theta_dot, l wn theta), so that
  // the plan brings cart and load to rest by then: terminal_weight (v^2 + (l th')^2 + (l wn th)^2).
  int terminal_step = 0;
  double terminal_weight = 0.0;
  // Beyond the paper (0 = cost (7)): the force penalty on the force's deviation from the force that
  // holds the reference speed, lambda_u (u - k w)^2 with k this (N per m/s; the model's viscous
  // friction), so that the penalty does not pull the cart below w at steady state. Without it the
  // plan trades speed for force on every move but the last, which it holds for the rest of the
  // horizon unpenalised: the 10 t crane (1500 Ns/m) settled at 0.96 alpha.
  double force_reference_ns_per_m = 0.0;
  double rope_length_m = 0.0;            // l for the terminal rows
  double natural_frequency_rad_s = 0.0;  // wn for the terminal rows
};

// Condenses the OCP (7)-(9) into the dense QP
//   min 1/2 z'Hz + g'z  s.t.  lb <= z <= ub,  lbA <= G z <= ubA
// once per parameter set. The decision variable is the force sequence in kN,
// z_i = u(k+i-1) / force_scale_n (i = 1..N_C), inputs after N_C hold z_{N_C}. Forces of
// about 1e3 N thus become O(1), the same order as the cart velocities of the general rows,
// which keeps the solvers' absolute tolerances meaningful. The cost is divided by a constant
// so that the largest diagonal entry of H is 1 (the minimiser does not change).
//
// Per step only g(x, w) = Fx x + fw w and the velocity bounds
// lbA = v_min - Pv x, ubA = v_max - Pv x change; G z is the forced part of the predicted cart
// velocities at k+1..k+N_P.
class MpcCondenser {
 public:
  static constexpr double kForceScaleN = 1000.0;

  // Throws std::invalid_argument naming the bad setting.
  MpcCondenser(const DiscreteModel& model, const OcpSettings& ocp, const Limits& limits);

  const QpStructure& structure() const { return structure_; }
  // Decision variables: the N_C force moves, then (with Limits::sway_max_deg > 0) two slacks,
  // s_v (m/s) on the velocity rows and s_theta (rad) on the sway rows, both >= 0.
  int num_variables() const { return static_cast<int>(structure_.H.rows()); }
  int num_moves() const { return num_moves_; }
  bool soft() const { return soft_; }
  int num_general_constraints() const { return static_cast<int>(structure_.G.rows()); }
  double force_scale_n() const { return kForceScaleN; }
  // Multiply the QP cost by this to get cost (7) up to a constant.
  double cost_scale() const { return cost_scale_; }

  // Fills the per-step data. The vectors must already have the right sizes
  // (num_variables(), num_general_constraints()): then nothing is allocated.
  void update(const State& x, double reference_mps, Eigen::VectorXd& g, Eigen::VectorXd& lbA,
              Eigen::VectorXd& ubA) const;

 private:
  QpStructure structure_;
  Eigen::Matrix<double, Eigen::Dynamic, 4> g_from_state_;         // Fx
  Eigen::VectorXd g_from_reference_;                              // fw
  Eigen::Matrix<double, Eigen::Dynamic, 4> velocity_from_state_;  // Pv: free cart velocity
  double velocity_min_mps_ = 0.0;
  double velocity_max_mps_ = 0.0;
  double cost_scale_ = 1.0;
  int num_moves_ = 0;
  bool soft_ = false;
  // Soft rows (soft_): G = [s Sv -1 0; s Sv +1 0; s Sa 0 -1; s Sa 0 +1] with one-sided bounds
  // (v <= v_max, v >= v_min, theta <= max, theta >= -max), and a constant gradient part.
  Eigen::Matrix<double, Eigen::Dynamic, 4> sway_from_state_;  // Pa: free sway angle
  double sway_max_rad_ = 0.0;
  Eigen::VectorXd g_const_;
};

}  // namespace antisway::control
