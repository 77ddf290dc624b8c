// The MPC's real-time QP solver: an exact dense dual active-set method, warm-started.
// Contract: solves QpSolver's dense convex QP (units are the caller's); the MPC thread calls
// solve(); all workspace is sized at construction, so solve() allocates nothing. Pure: no I/O,
// threads or clocks (the iteration cap bounds a solve, not a timer).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "control/qp_solver.hpp"

namespace antisway::control {

// Exact dense dual active-set QP solver (Goldfarb & Idnani 1983) for small strictly convex QPs.
//
// H is factorised once (H = L L'), so the unconstrained minimiser -H^-1 g costs one n x n
// product; the method then adds the most violated constraint at a time while keeping the
// multipliers non-negative (dual feasibility), with J = L^-T Q and R updated by Givens rotations.
// Every two-sided row becomes two one-sided constraints: for the paper's MPC (N_C = 5,
// N_P = 30) these are 10 bound and 60 general constraints.
//
// Warm start: the active set of the previous solve is re-added first; the equality-constrained
// minimiser on it is kept if its multipliers are non-negative (constraints with negative
// multipliers are dropped one by one), and the dual iteration continues from there. In MPC
// the active set rarely changes from one period to the next, so most solves end after that.
//
// solve() allocates nothing: all workspace is sized at construction.
class ActiveSetQpSolver final : public QpSolver {
 public:
  // Throws std::invalid_argument if H is not symmetric positive definite, sizes disagree or
  // lb > ub. max_iterations caps the number of active-set changes per solve (>= 0).
  ActiveSetQpSolver(const QpStructure& qp, int max_iterations);

  // z is only an output here (the warm start is the previous active set); on kOptimal it is the
  // minimiser, on kIterationLimit and kInfeasible the last iterate clipped to [lb, ub].
  // iterations counts active-set changes.
  SolveStatus solve(const Eigen::VectorXd& g, const Eigen::VectorXd& lbA,
                    const Eigen::VectorXd& ubA, Eigen::VectorXd& z, int& iterations) override;

  // Replaces H and G by matrices of the same sizes (the QP rebuilt for a new rope length), keeping
  // the bounds and the warm start; allocates nothing. Returns false, leaving the solver as it was,
  // when the sizes differ, an entry is not finite or H is not positive definite.
  bool set_matrices(const Eigen::MatrixXd& H, const Eigen::MatrixXd& G);

  void forget_warm_start() { previous_count_ = 0; }
  // The warm start (the last active set) of another solver of the same sizes, whose problem is
  // this one's with other weights (the next plan of a shrinking horizon); no allocation.
  // Throws std::invalid_argument when the sizes differ.
  void adopt_warm_start(const ActiveSetQpSolver& from);
  // One-sided constraints of the last solve's active set: index 2*j + side, j < n a variable
  // bound, j >= n general row j - n; side 0 lower, 1 upper.
  int active_count() const { return previous_count_; }
  int active_constraint(int i) const { return previous_active_[static_cast<std::size_t>(i)]; }

 private:
  double row_value(int j, const double* z) const;  // a_j' z
  double slack(int k, const double* z) const;      // >= 0 when constraint k holds
  double rhs(int k) const;                         // b_k of n_k' z >= b_k
  void project_on_normal(int k, double* d) const;  // d = J' n_k
  bool add_constraint(int k);                      // uses d_; false if linearly dependent
  void drop_constraint(int position);              // also shifts the pending multiplier u_[q]
  void solve_on_active_set();                      // z_, u_ from z0_ and the active set
  SolveStatus finish(SolveStatus status, Eigen::VectorXd& z);

  int n_ = 0;   // variables
  int mg_ = 0;  // general rows
  int max_iterations_ = 0;
  std::vector<double> g_rows_;         // G row-major, mg x n
  std::vector<double> h_inverse_;      // n x n
  std::vector<double> j0_;             // L^-T, column-major
  std::vector<double> lower_, upper_;  // per two-sided row: bounds then general rows

  // Workspace (column-major n x n for J and R).
  std::vector<double> j_, r_, d_, z0_, z_, step_, r_vec_, u_, residual_;
  std::vector<int> active_;
  std::vector<std::uint8_t> is_active_;  // per two-sided row
  int q_ = 0;
  double r_norm_ = 1.0;
  // set_matrices()'s factorisation workspace, sized at construction.
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd l_inverse_;
  std::vector<int> previous_active_;
  int previous_count_ = 0;
};

}  // namespace antisway::control
