#include "control/active_set_qp_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace antisway::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Constraint violation accepted as satisfied, in the QP's units (kN, m/s for the MPC).
constexpr double kPrimalTolerance = 1e-11;
// Below this a step component counts as zero (relative to the norms involved).
constexpr double kZeroTolerance = 1e-13;

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("ActiveSetQpSolver: " + what);
}

}  // namespace

ActiveSetQpSolver::ActiveSetQpSolver(const QpStructure& qp, int max_iterations)
    : n_(static_cast<int>(qp.H.rows())),
      mg_(static_cast<int>(qp.G.rows())),
      max_iterations_(max_iterations) {
  require(n_ >= 1 && qp.H.cols() == n_, "H must be square and non-empty");
  require(qp.G.cols() == n_ || mg_ == 0, "G must have as many columns as H");
  require(qp.lb.size() == n_ && qp.ub.size() == n_, "lb and ub must have one entry per variable");
  require(max_iterations >= 0, "max_iterations must be >= 0");
  require(qp.H.allFinite() && qp.G.allFinite(), "H and G must be finite");
  require(((qp.H - qp.H.transpose()).array().abs() <= 1e-12 * qp.H.cwiseAbs().maxCoeff()).all(),
          "H must be symmetric");
  for (int i = 0; i < n_; ++i) {
    require(!std::isnan(qp.lb[i]) && !std::isnan(qp.ub[i]) && qp.lb[i] <= qp.ub[i],
            "bound " + std::to_string(i) + " must satisfy lb <= ub");
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(qp.H);
  require(llt.info() == Eigen::Success, "H must be positive definite");
  const Eigen::MatrixXd l_inverse = llt.matrixL().solve(Eigen::MatrixXd::Identity(n_, n_));  // L^-1
  const Eigen::MatrixXd j0 = l_inverse.transpose();                                          // L^-T
  const Eigen::MatrixXd h_inverse = j0 * j0.transpose();

  const auto nn = static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_);
  const auto p = static_cast<std::size_t>(n_ + mg_);
  g_rows_.resize(static_cast<std::size_t>(mg_) * static_cast<std::size_t>(n_));
  for (int row = 0; row < mg_; ++row) {
    for (int c = 0; c < n_; ++c) g_rows_[static_cast<std::size_t>(row * n_ + c)] = qp.G(row, c);
  }
  h_inverse_.assign(h_inverse.data(), h_inverse.data() + nn);
  j0_.assign(j0.data(), j0.data() + nn);
  lower_.assign(p, 0.0);
  upper_.assign(p, 0.0);
  for (int i = 0; i < n_; ++i) {
    lower_[static_cast<std::size_t>(i)] = qp.lb[i];
    upper_[static_cast<std::size_t>(i)] = qp.ub[i];
  }
  j_.assign(nn, 0.0);
  r_.assign(nn, 0.0);
  d_.assign(static_cast<std::size_t>(n_), 0.0);
  z0_.assign(static_cast<std::size_t>(n_), 0.0);
  z_.assign(static_cast<std::size_t>(n_), 0.0);
  step_.assign(static_cast<std::size_t>(n_), 0.0);
  r_vec_.assign(static_cast<std::size_t>(n_), 0.0);
  residual_.assign(static_cast<std::size_t>(n_), 0.0);
  u_.assign(static_cast<std::size_t>(n_ + 1), 0.0);
  active_.assign(static_cast<std::size_t>(n_ + 1), 0);
  is_active_.assign(p, 0);
  previous_active_.assign(static_cast<std::size_t>(n_), 0);
  // Its workspace, sized here; compute() on a valid matrix rather than assigning LLT(n_), whose
  // status Eigen leaves unset (the move would read it: UBSan's invalid enum load).
  llt_.compute(Eigen::MatrixXd::Identity(n_, n_));
  l_inverse_.setZero(n_, n_);
}

bool ActiveSetQpSolver::set_matrices(const Eigen::MatrixXd& H, const Eigen::MatrixXd& G) {
  if (H.rows() != n_ || H.cols() != n_ || G.rows() != mg_ || (mg_ > 0 && G.cols() != n_)) {
    return false;
  }
  // Finite iff x * 0 is 0 for every entry (NaN for inf and NaN): one vectorised sum instead of
  // allFinite()'s entry-by-entry test, which took a third of this call for a 265-row G.
  const auto all_finite = [](const Eigen::MatrixXd& m) {
    return m.size() == 0 || (m.array() * 0.0).sum() == 0.0;
  };
  if (!all_finite(H) || !all_finite(G)) return false;
  llt_.compute(H);
  if (llt_.info() != Eigen::Success) return false;
  l_inverse_.setIdentity();
  llt_.matrixL().solveInPlace(l_inverse_);
  // j0_ = L^-T and h_inverse_ = L^-T L^-1, both column-major as in the constructor.
  const auto n = static_cast<std::size_t>(n_);
  for (int c = 0; c < n_; ++c) {
    for (int r = 0; r < n_; ++r)
      j0_[static_cast<std::size_t>(c) * n + static_cast<std::size_t>(r)] = l_inverse_(c, r);
  }
  // L^-1 is lower triangular: the terms with k < max(r, c) are zeros, and H^-1 is symmetric. The
  // same products in the same order as the full sum, so the same bits, in a sixth of the work
  // (HoistingMpc calls this every period the rope moves).
  for (int c = 0; c < n_; ++c) {
    for (int r = c; r < n_; ++r) {
      double v = 0.0;
      for (int k = r; k < n_; ++k) v += l_inverse_(k, r) * l_inverse_(k, c);
      h_inverse_[static_cast<std::size_t>(c) * n + static_cast<std::size_t>(r)] = v;
      h_inverse_[static_cast<std::size_t>(r) * n + static_cast<std::size_t>(c)] = v;
    }
  }
  for (int row = 0; row < mg_; ++row) {
    for (int c = 0; c < n_; ++c) g_rows_[static_cast<std::size_t>(row * n_ + c)] = G(row, c);
  }
  return true;
}

double ActiveSetQpSolver::row_value(int j, const double* z) const {
  if (j < n_) return z[j];
  const double* a = &g_rows_[static_cast<std::size_t>((j - n_) * n_)];
  double v = 0.0;
  for (int c = 0; c < n_; ++c) v += a[c] * z[c];
  return v;
}

double ActiveSetQpSolver::rhs(int k) const {
  const auto j = static_cast<std::size_t>(k >> 1);
  return (k & 1) ? -upper_[j] : lower_[j];
}

double ActiveSetQpSolver::slack(int k, const double* z) const {
  const double v = row_value(k >> 1, z);
  const auto j = static_cast<std::size_t>(k >> 1);
  return (k & 1) ? upper_[j] - v : v - lower_[j];
}

void ActiveSetQpSolver::project_on_normal(int k, double* d) const {
  const int j = k >> 1;
  const double sign = (k & 1) ? -1.0 : 1.0;
  for (int c = 0; c < n_; ++c) {
    const double* jc = &j_[static_cast<std::size_t>(c * n_)];
    double v;
    if (j < n_) {
      v = jc[j];
    } else {
      const double* a = &g_rows_[static_cast<std::size_t>((j - n_) * n_)];
      v = 0.0;
      for (int r = 0; r < n_; ++r) v += jc[r] * a[r];
    }
    d[c] = sign * v;
  }
}

// Rotates d_[q..n) onto d_[q] (applying the same rotations to the columns of J) and appends
// d_[0..q] as the new column of R.
bool ActiveSetQpSolver::add_constraint(int k) {
  double* d = d_.data();
  for (int c = n_ - 1; c > q_; --c) {
    double cc = d[c - 1];
    double ss = d[c];
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    d[c] = 0.0;
    cc /= h;
    ss /= h;
    if (cc < 0.0) {
      cc = -cc;
      ss = -ss;
      d[c - 1] = -h;
    } else {
      d[c - 1] = h;
    }
    const double xny = ss / (1.0 + cc);
    double* ja = &j_[static_cast<std::size_t>((c - 1) * n_)];
    double* jb = &j_[static_cast<std::size_t>(c * n_)];
    for (int r = 0; r < n_; ++r) {
      const double t1 = ja[r];
      const double t2 = jb[r];
      ja[r] = t1 * cc + t2 * ss;
      jb[r] = xny * (t1 + ja[r]) - t2;
    }
  }
  if (std::abs(d[q_]) <= kZeroTolerance * r_norm_) return false;
  double* rc = &r_[static_cast<std::size_t>(q_ * n_)];
  for (int i = 0; i <= q_; ++i) rc[i] = d[i];
  r_norm_ = std::max(r_norm_, std::abs(d[q_]));
  active_[static_cast<std::size_t>(q_)] = k;
  is_active_[static_cast<std::size_t>(k >> 1)] = 1;
  ++q_;
  return true;
}

// Removes column `position` of R, then restores its triangular shape with Givens rotations on
// rows (and the matching columns of J).
void ActiveSetQpSolver::drop_constraint(int position) {
  is_active_[static_cast<std::size_t>(active_[static_cast<std::size_t>(position)] >> 1)] = 0;
  for (int i = position; i < q_; ++i) {
    active_[static_cast<std::size_t>(i)] = active_[static_cast<std::size_t>(i + 1)];
    u_[static_cast<std::size_t>(i)] = u_[static_cast<std::size_t>(i + 1)];
  }
  for (int i = position; i < q_ - 1; ++i) {
    double* dst = &r_[static_cast<std::size_t>(i * n_)];
    const double* src = &r_[static_cast<std::size_t>((i + 1) * n_)];
    for (int r = 0; r < n_; ++r) dst[r] = src[r];
  }
  --q_;
  for (int r = 0; r < n_; ++r) r_[static_cast<std::size_t>(q_ * n_ + r)] = 0.0;
  auto R = [this](int row, int col) -> double& {
    return r_[static_cast<std::size_t>(col * n_ + row)];
  };
  for (int j = position; j < q_; ++j) {
    double cc = R(j, j);
    double ss = R(j + 1, j);
    const double h = std::hypot(cc, ss);
    if (h == 0.0) continue;
    cc /= h;
    ss /= h;
    R(j + 1, j) = 0.0;
    if (cc < 0.0) {
      R(j, j) = -h;
      cc = -cc;
      ss = -ss;
    } else {
      R(j, j) = h;
    }
    const double xny = ss / (1.0 + cc);
    for (int c = j + 1; c < q_; ++c) {
      const double t1 = R(j, c);
      const double t2 = R(j + 1, c);
      R(j, c) = t1 * cc + t2 * ss;
      R(j + 1, c) = xny * (t1 + R(j, c)) - t2;
    }
    double* ja = &j_[static_cast<std::size_t>(j * n_)];
    double* jb = &j_[static_cast<std::size_t>((j + 1) * n_)];
    for (int r = 0; r < n_; ++r) {
      const double t1 = ja[r];
      const double t2 = jb[r];
      ja[r] = t1 * cc + t2 * ss;
      jb[r] = xny * (ja[r] + t1) - t2;
    }
  }
}

// Minimiser with the active constraints as equalities: with N_A'J = [R' 0] and H^-1 = J J',
// w = R^-T (b_A - N_A' z0), z = z0 + J_1 w, multipliers u = R^-1 w.
void ActiveSetQpSolver::solve_on_active_set() {
  auto R = [this](int row, int col) { return r_[static_cast<std::size_t>(col * n_ + row)]; };
  double* w = residual_.data();
  for (int i = 0; i < q_; ++i) {
    const int k = active_[static_cast<std::size_t>(i)];
    double v = rhs(k) - ((k & 1) ? -row_value(k >> 1, z0_.data()) : row_value(k >> 1, z0_.data()));
    for (int m = 0; m < i; ++m) v -= R(m, i) * w[m];
    w[i] = v / R(i, i);
  }
  for (int r = 0; r < n_; ++r) z_[static_cast<std::size_t>(r)] = z0_[static_cast<std::size_t>(r)];
  for (int i = 0; i < q_; ++i) {
    const double* ji = &j_[static_cast<std::size_t>(i * n_)];
    for (int r = 0; r < n_; ++r) z_[static_cast<std::size_t>(r)] += ji[r] * w[i];
  }
  for (int i = q_ - 1; i >= 0; --i) {
    double v = w[i];
    for (int m = i + 1; m < q_; ++m) v -= R(i, m) * u_[static_cast<std::size_t>(m)];
    u_[static_cast<std::size_t>(i)] = v / R(i, i);
  }
}

SolveStatus ActiveSetQpSolver::finish(SolveStatus status, Eigen::VectorXd& z) {
  const bool clip = status != SolveStatus::kOptimal;
  for (int i = 0; i < n_; ++i) {
    double v = z_[static_cast<std::size_t>(i)];
    if (clip) {
      if (!std::isfinite(v)) v = 0.0;
      v = std::clamp(v, lower_[static_cast<std::size_t>(i)], upper_[static_cast<std::size_t>(i)]);
    }
    z[i] = v;
  }
  if (status == SolveStatus::kOptimal || status == SolveStatus::kIterationLimit) {
    for (int i = 0; i < q_; ++i) {
      previous_active_[static_cast<std::size_t>(i)] = active_[static_cast<std::size_t>(i)];
    }
    previous_count_ = q_;
  } else {
    previous_count_ = 0;
  }
  return status;
}

void ActiveSetQpSolver::adopt_warm_start(const ActiveSetQpSolver& from) {
  if (from.n_ != n_ || from.mg_ != mg_) {
    throw std::invalid_argument("active-set QP: a warm start from a solver of other sizes");
  }
  std::copy_n(from.previous_active_.begin(), from.previous_count_, previous_active_.begin());
  previous_count_ = from.previous_count_;
}

SolveStatus ActiveSetQpSolver::solve(const Eigen::VectorXd& g, const Eigen::VectorXd& lbA,
                                     const Eigen::VectorXd& ubA, Eigen::VectorXd& z,
                                     int& iterations) {
  iterations = 0;
  if (g.size() != n_ || lbA.size() != mg_ || ubA.size() != mg_ || z.size() != n_) {
    return SolveStatus::kSolverError;
  }
  if (!g.allFinite()) return SolveStatus::kNonFiniteInput;
  for (int i = 0; i < mg_; ++i) {
    if (std::isnan(lbA[i]) || std::isnan(ubA[i])) return SolveStatus::kNonFiniteInput;
  }
  for (int i = 0; i < mg_; ++i) {
    if (lbA[i] > ubA[i]) {
      previous_count_ = 0;
      return SolveStatus::kInfeasible;
    }
    lower_[static_cast<std::size_t>(n_ + i)] = lbA[i];
    upper_[static_cast<std::size_t>(n_ + i)] = ubA[i];
  }

  // Unconstrained minimiser and the initial factorisation J = L^-T, empty active set.
  for (int r = 0; r < n_; ++r) {
    double v = 0.0;
    for (int c = 0; c < n_; ++c) v -= h_inverse_[static_cast<std::size_t>(c * n_ + r)] * g[c];
    z0_[static_cast<std::size_t>(r)] = v;
    z_[static_cast<std::size_t>(r)] = v;
  }
  std::copy(j0_.begin(), j0_.end(), j_.begin());
  std::fill(is_active_.begin(), is_active_.end(), std::uint8_t{0});
  q_ = 0;
  r_norm_ = 1.0;

  // Warm start from the previous active set.
  if (previous_count_ > 0) {
    for (int i = 0; i < previous_count_; ++i) {
      const int k = previous_active_[static_cast<std::size_t>(i)];
      if (is_active_[static_cast<std::size_t>(k >> 1)]) continue;
      project_on_normal(k, d_.data());
      add_constraint(k);  // a dependent row is simply left out
    }
    solve_on_active_set();
    for (;;) {
      int worst = -1;
      double most_negative = 0.0;
      for (int i = 0; i < q_; ++i) {
        if (u_[static_cast<std::size_t>(i)] < most_negative) {
          most_negative = u_[static_cast<std::size_t>(i)];
          worst = i;
        }
      }
      if (worst < 0) break;
      drop_constraint(worst);
      solve_on_active_set();
    }
  }

  for (;;) {
    // Step 1: the most violated inactive constraint.
    int k = -1;
    double worst_slack = -kPrimalTolerance;
    for (int j = 0; j < n_ + mg_; ++j) {
      if (is_active_[static_cast<std::size_t>(j)]) continue;
      const double v = row_value(j, z_.data());
      const double below = v - lower_[static_cast<std::size_t>(j)];
      const double above = upper_[static_cast<std::size_t>(j)] - v;
      if (below < worst_slack) {
        worst_slack = below;
        k = 2 * j;
      }
      if (above < worst_slack) {
        worst_slack = above;
        k = 2 * j + 1;
      }
    }
    if (k < 0) return finish(SolveStatus::kOptimal, z);
    if (iterations >= max_iterations_) return finish(SolveStatus::kIterationLimit, z);

    u_[static_cast<std::size_t>(q_)] = 0.0;  // multiplier of the constraint being added
    for (;;) {
      ++iterations;
      // Step 2a: primal direction (in the null space of the active normals) and dual direction.
      project_on_normal(k, d_.data());
      double d2_squared = 0.0;
      double d_squared = 0.0;
      for (int c = 0; c < n_; ++c) {
        d_squared += d_[static_cast<std::size_t>(c)] * d_[static_cast<std::size_t>(c)];
      }
      for (int r = 0; r < n_; ++r) step_[static_cast<std::size_t>(r)] = 0.0;
      for (int c = q_; c < n_; ++c) {
        const double dc = d_[static_cast<std::size_t>(c)];
        d2_squared += dc * dc;
        const double* jc = &j_[static_cast<std::size_t>(c * n_)];
        for (int r = 0; r < n_; ++r) step_[static_cast<std::size_t>(r)] += jc[r] * dc;
      }
      for (int i = q_ - 1; i >= 0; --i) {
        double v = d_[static_cast<std::size_t>(i)];
        for (int m = i + 1; m < q_; ++m) {
          v -= r_[static_cast<std::size_t>(m * n_ + i)] * r_vec_[static_cast<std::size_t>(m)];
        }
        r_vec_[static_cast<std::size_t>(i)] = v / r_[static_cast<std::size_t>(i * n_ + i)];
      }
      // Step 2b: largest dual step keeping the multipliers >= 0, and the full primal step.
      int blocking = -1;
      double dual_step = kInf;
      for (int i = 0; i < q_; ++i) {
        const double ri = r_vec_[static_cast<std::size_t>(i)];
        if (ri > kZeroTolerance) {
          const double ratio = std::max(0.0, u_[static_cast<std::size_t>(i)]) / ri;
          if (ratio < dual_step) {
            dual_step = ratio;
            blocking = i;
          }
        }
      }
      const bool has_primal_direction = d2_squared > kZeroTolerance * kZeroTolerance * d_squared;
      const double full_step = has_primal_direction ? -slack(k, z_.data()) / d2_squared : kInf;
      const double t = std::min(dual_step, full_step);
      if (t == kInf) return finish(SolveStatus::kInfeasible, z);  // no way to satisfy k

      // Step 2c: take the step.
      if (has_primal_direction) {
        for (int r = 0; r < n_; ++r) {
          z_[static_cast<std::size_t>(r)] += t * step_[static_cast<std::size_t>(r)];
        }
      }
      for (int i = 0; i < q_; ++i) {
        u_[static_cast<std::size_t>(i)] -= t * r_vec_[static_cast<std::size_t>(i)];
      }
      u_[static_cast<std::size_t>(q_)] += t;
      if (t == full_step) {
        // d_ is still J' n_k: J has not changed since it was computed.
        if (!add_constraint(k)) return finish(SolveStatus::kSolverError, z);
        break;
      }
      drop_constraint(blocking);
      if (iterations >= max_iterations_) return finish(SolveStatus::kIterationLimit, z);
    }
  }
}

}  // namespace antisway::control
