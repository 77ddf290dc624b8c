#include "control/ipopt_qp_solver.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::control {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt reads |bound| >= 1e19 as "no bound".
constexpr double kIpoptInfinity = 1e20;

double to_ipopt_bound(double b) { return std::clamp(b, -kIpoptInfinity, kIpoptInfinity); }

// The QP  min 1/2 z'Hz + g'z,  lb <= z <= ub,  lbA <= G z <= ubA  as an Ipopt TNLP.
// Jacobian (G) and Hessian (H, lower triangle) are dense and constant.
class QpTnlp final : public Ipopt::TNLP {
 public:
  explicit QpTnlp(const QpStructure& qp) : qp_(qp), solution_(qp.H.rows()) {}

  void set_problem(const Eigen::VectorXd* g, const Eigen::VectorXd* lbA, const Eigen::VectorXd* ubA,
                   const Eigen::VectorXd* start) {
    g_ = g;
    lbA_ = lbA;
    ubA_ = ubA;
    start_ = start;
    have_solution_ = false;
  }
  const Eigen::VectorXd& solution() const { return solution_; }
  bool have_solution() const { return have_solution_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = static_cast<Index>(qp_.H.rows());
    m = static_cast<Index>(qp_.G.rows());
    nnz_jac_g = n * m;
    nnz_h_lag = n * (n + 1) / 2;
    index_style = TNLP::C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = to_ipopt_bound(qp_.lb[i]);
      x_u[i] = to_ipopt_bound(qp_.ub[i]);
    }
    for (Index i = 0; i < m; ++i) {
      g_l[i] = to_ipopt_bound((*lbA_)[i]);
      g_u[i] = to_ipopt_bound((*ubA_)[i]);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (!init_x || init_z || init_lambda) return false;  // only a primal start is offered
    for (Index i = 0; i < n; ++i) {
      const double v = (*start_)[i];
      x[i] = std::isfinite(v) ? v : 0.0;
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    obj_value = 0.5 * z.dot(qp_.H * z) + g_->dot(z);
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    Eigen::Map<Eigen::VectorXd>(grad_f, n) = qp_.H * z + *g_;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    Eigen::Map<Eigen::VectorXd>(g, m) = qp_.G * z;
    return true;
  }

  bool eval_jac_g(Index n, const Number*, bool, Index m, Index, Index* i_row, Index* j_col,
                  Number* values) override {
    Index k = 0;
    for (Index r = 0; r < m; ++r) {
      for (Index c = 0; c < n; ++c, ++k) {
        if (values == nullptr) {
          i_row[k] = r;
          j_col[k] = c;
        } else {
          values[k] = qp_.G(r, c);
        }
      }
    }
    return true;
  }

  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* i_row, Index* j_col, Number* values) override {
    Index k = 0;
    for (Index r = 0; r < n; ++r) {
      for (Index c = 0; c <= r; ++c, ++k) {
        if (values == nullptr) {
          i_row[k] = r;
          j_col[k] = c;
        } else {
          values[k] = obj_factor * qp_.H(r, c);  // constraints are linear: no lambda terms
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    have_solution_ = solution_.allFinite();
  }

 private:
  const QpStructure& qp_;
  const Eigen::VectorXd* g_ = nullptr;
  const Eigen::VectorXd* lbA_ = nullptr;
  const Eigen::VectorXd* ubA_ = nullptr;
  const Eigen::VectorXd* start_ = nullptr;
  Eigen::VectorXd solution_;
  bool have_solution_ = false;
};

SolveStatus to_solve_status(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return SolveStatus::kOptimal;
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Maximum_CpuTime_Exceeded:
    case Ipopt::Solved_To_Acceptable_Level:  // tolerance not met: not the optimum we promise
      return SolveStatus::kIterationLimit;
    case Ipopt::Infeasible_Problem_Detected:
      return SolveStatus::kInfeasible;
    case Ipopt::Invalid_Number_Detected:
      return SolveStatus::kNonFiniteInput;
    default:
      return SolveStatus::kSolverError;
  }
}

}  // namespace

struct IpoptQpSolver::Impl {
  QpStructure qp;
  Ipopt::SmartPtr<QpTnlp> tnlp;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
};

IpoptQpSolver::IpoptQpSolver(const QpStructure& qp, const Options& options)
    : impl_(std::make_unique<Impl>()) {
  const auto n = qp.H.rows();
  if (n < 1 || qp.H.cols() != n || (qp.G.rows() > 0 && qp.G.cols() != n) || qp.lb.size() != n ||
      qp.ub.size() != n) {
    throw std::invalid_argument("IpoptQpSolver: inconsistent QP sizes");
  }
  if (options.max_iterations < 1 || !(options.tolerance > 0.0)) {
    throw std::invalid_argument("IpoptQpSolver: max_iterations must be >= 1 and tolerance > 0");
  }
  impl_->qp = qp;
  impl_->tnlp = new QpTnlp(impl_->qp);
  impl_->app = IpoptApplicationFactory();
  auto& o = *impl_->app->Options();
  o.SetStringValue("sb", "yes");  // no banner
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("hessian_approximation", "exact");
  o.SetStringValue("hessian_constant", "yes");
  o.SetStringValue("jac_c_constant", "yes");
  o.SetStringValue("jac_d_constant", "yes");
  o.SetNumericValue("tol", options.tolerance);
  o.SetNumericValue("acceptable_tol", options.tolerance);
  o.SetIntegerValue("max_iter", options.max_iterations);
  // Ipopt relaxes bounds by 1e-8 relative by default; the solution must meet them exactly.
  o.SetNumericValue("bound_relax_factor", 0.0);
  // Predictor-corrector: Ipopt's recommendation for convex QPs, about twice as fast here as the
  // default line search (measured on the paper's MPC problem) at the same accuracy.
  o.SetStringValue("mehrotra_algorithm", "yes");
  if (impl_->app->Initialize() != Ipopt::Solve_Succeeded) {
    throw std::runtime_error("IpoptQpSolver: Ipopt failed to initialise");
  }
}

IpoptQpSolver::~IpoptQpSolver() = default;

SolveStatus IpoptQpSolver::solve(const Eigen::VectorXd& g, const Eigen::VectorXd& lbA,
                                 const Eigen::VectorXd& ubA, Eigen::VectorXd& z, int& iterations) {
  iterations = 0;
  const auto n = impl_->qp.H.rows();
  const auto m = impl_->qp.G.rows();
  if (g.size() != n || lbA.size() != m || ubA.size() != m || z.size() != n) {
    return SolveStatus::kSolverError;
  }
  if (!g.allFinite() || lbA.array().isNaN().any() || ubA.array().isNaN().any()) {
    return SolveStatus::kNonFiniteInput;
  }
  if ((lbA.array() > ubA.array()).any()) return SolveStatus::kInfeasible;

  impl_->tnlp->set_problem(&g, &lbA, &ubA, &z);
  Ipopt::ApplicationReturnStatus ipopt_status;
  try {
    ipopt_status = impl_->app->OptimizeTNLP(impl_->tnlp);
  } catch (...) {
    return SolveStatus::kSolverError;
  }
  const auto stats = impl_->app->Statistics();
  if (IsValid(stats)) iterations = stats->IterationCount();
  SolveStatus status = to_solve_status(ipopt_status);
  if (!impl_->tnlp->have_solution()) {
    return status == SolveStatus::kOptimal ? SolveStatus::kSolverError : status;
  }
  z = impl_->tnlp->solution();
  if (status != SolveStatus::kOptimal) {
    z = z.cwiseMax(impl_->qp.lb).cwiseMin(impl_->qp.ub);  // bound-feasible, as promised
  }
  return status;
}

}  // namespace antisway::control
