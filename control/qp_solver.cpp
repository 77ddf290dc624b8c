#include "control/qp_solver.hpp"

namespace antisway::control {

const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::kNotSolved:
      return "not-solved";
    case SolveStatus::kOptimal:
      return "optimal";
    case SolveStatus::kIterationLimit:
      return "iteration-limit";
    case SolveStatus::kInfeasible:
      return "infeasible";
    case SolveStatus::kNonFiniteInput:
      return "non-finite-input";
    case SolveStatus::kSolverError:
      return "solver-error";
  }
  return "unknown";
}

}  // namespace antisway::control
