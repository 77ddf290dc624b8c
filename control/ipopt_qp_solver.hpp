// The reference QP solver: QpSolver on Ipopt (interior point), for cross-checking the
// active-set solver offline.
// Contract: same problem as QpSolver; Ipopt allocates inside every solve, so never the RT
// thread's or the MPC deadline's solver; no threads or clocks of its own; Ipopt prints nothing.
#pragma once

#include <Eigen/Dense>
#include <memory>

#include "control/qp_solver.hpp"

namespace antisway::control {

// QpSolver on Ipopt (interior point) through its C++ TNLP interface: the reference solver.
// Set up for a convex QP: constant Hessian and Jacobians, exact Hessian, tight tolerance,
// no output. The Ipopt application and the problem adapter are created once here; each solve
// only points the adapter at the new g, lbA, ubA and re-runs the optimisation, starting from z.
// Ipopt allocates during a solve, so this solver is for offline use and cross-checking.
class IpoptQpSolver final : public QpSolver {
 public:
  struct Options {
    int max_iterations = 200;
    // Ipopt "tol" on the scaled KKT error. 1e-13 puts the MPC forces within ~3e-5 N of the
    // exact (active-set) solution; 1e-11 leaves up to ~7e-3 N near degenerate active sets.
    double tolerance = 1e-13;
  };

  // Throws std::invalid_argument on inconsistent sizes, std::runtime_error if Ipopt fails to start.
  IpoptQpSolver(const QpStructure& qp, const Options& options);
  ~IpoptQpSolver() override;
  IpoptQpSolver(const IpoptQpSolver&) = delete;
  IpoptQpSolver& operator=(const IpoptQpSolver&) = delete;

  SolveStatus solve(const Eigen::VectorXd& g, const Eigen::VectorXd& lbA,
                    const Eigen::VectorXd& ubA, Eigen::VectorXd& z, int& iterations) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace antisway::control
