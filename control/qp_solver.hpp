// The dense convex QP the MPC solves, the solver interface and the solve status.
// Contract: H, G and the bounds fixed at construction, g, lbA, ubA per solve; z carries the warm
// start in and the solution out. Implementations say whether solve() allocates.
#pragma once

#include <Eigen/Dense>

namespace antisway::control {

enum class SolveStatus {
  kNotSolved,
  kOptimal,
  kIterationLimit,  // cap reached: the returned point is feasible for the bounds but not optimal
  kInfeasible,
  kNonFiniteInput,
  kSolverError,
};

const char* to_string(SolveStatus s);

// Dense convex QP:  min 1/2 z'Hz + g'z  s.t.  lb <= z <= ub,  lbA <= G z <= ubA.
// H, G, lb, ub are fixed at construction (they depend only on parameters);
// g, lbA, ubA change per solve.
struct QpStructure {
  Eigen::MatrixXd H;
  Eigen::MatrixXd G;
  Eigen::VectorXd lb;
  Eigen::VectorXd ub;
};

class QpSolver {
 public:
  virtual ~QpSolver() = default;
  // z holds the warm start on entry and the solution on exit.
  virtual SolveStatus solve(const Eigen::VectorXd& g, const Eigen::VectorXd& lbA,
                            const Eigen::VectorXd& ubA, Eigen::VectorXd& z, int& iterations) = 0;
};

}  // namespace antisway::control
