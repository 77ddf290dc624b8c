#pragma once
// Independent optimality check of a solution of
//   min 1/2 z'Hz + g'z  s.t.  lb <= z <= ub,  lbA <= G z <= ubA
// for the QP tests: the multipliers are recovered here by non-negative least squares on the
// constraints that are active at z, not taken from any solver.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace antisway::test {

// Lawson-Hanson: min |A x - b| subject to x >= 0.
inline Eigen::VectorXd nonnegative_least_squares(const Eigen::MatrixXd& a,
                                                 const Eigen::VectorXd& b) {
  const int n = static_cast<int>(a.cols());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  if (n == 0) return x;
  std::vector<bool> passive(static_cast<std::size_t>(n), false);
  const double tiny = 1e-14 * (1.0 + a.norm() * b.norm());
  for (int outer = 0; outer < 3 * n + 10; ++outer) {
    const Eigen::VectorXd w = a.transpose() * (b - a * x);
    int t = -1;
    double best = tiny;
    for (int j = 0; j < n; ++j) {
      if (!passive[static_cast<std::size_t>(j)] && w[j] > best) {
        best = w[j];
        t = j;
      }
    }
    if (t < 0) break;
    passive[static_cast<std::size_t>(t)] = true;
    for (int inner = 0; inner < 3 * n + 10; ++inner) {
      std::vector<int> idx;
      for (int j = 0; j < n; ++j) {
        if (passive[static_cast<std::size_t>(j)]) idx.push_back(j);
      }
      Eigen::MatrixXd ap(a.rows(), static_cast<Eigen::Index>(idx.size()));
      for (std::size_t i = 0; i < idx.size(); ++i) {
        ap.col(static_cast<Eigen::Index>(i)) = a.col(idx[i]);
      }
      const Eigen::VectorXd sp = ap.colPivHouseholderQr().solve(b);
      Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
      for (std::size_t i = 0; i < idx.size(); ++i) s[idx[i]] = sp[static_cast<Eigen::Index>(i)];
      bool all_positive = true;
      for (int j : idx) all_positive = all_positive && s[j] > 0.0;
      if (all_positive) {
        x = s;
        break;
      }
      double alpha = 1.0;
      for (int j : idx) {
        if (s[j] <= 0.0) alpha = std::min(alpha, x[j] / (x[j] - s[j]));
      }
      x += alpha * (s - x);
      for (int j : idx) {
        if (x[j] <= tiny) {
          x[j] = 0.0;
          passive[static_cast<std::size_t>(j)] = false;
        }
      }
    }
  }
  return x;
}

struct KktResult {
  double stationarity = 0.0;      // |Hz + g - sum of multiplier-weighted normals|, relative
  double primal_violation = 0.0;  // largest constraint violation
  double complementarity = 0.0;   // largest |multiplier * slack|, relative
  double min_multiplier = 0.0;    // recovered multipliers are >= 0 by construction
  int active = 0;                 // constraints taken as active
};

// active_tolerance: a constraint with slack below it counts as active.
inline KktResult check_kkt(const Eigen::MatrixXd& h, const Eigen::VectorXd& g,
                           const Eigen::MatrixXd& gm, const Eigen::VectorXd& lb,
                           const Eigen::VectorXd& ub, const Eigen::VectorXd& lba,
                           const Eigen::VectorXd& uba, const Eigen::VectorXd& z,
                           double active_tolerance) {
  const int n = static_cast<int>(z.size());
  const int m = static_cast<int>(gm.rows());
  // Rows as (normal, value, lower, upper): bounds first.
  Eigen::MatrixXd rows(n + m, n);
  rows << Eigen::MatrixXd::Identity(n, n), gm;
  Eigen::VectorXd lo(n + m), hi(n + m);
  lo << lb, lba;
  hi << ub, uba;
  const Eigen::VectorXd values = rows * z;
  KktResult r;
  std::vector<Eigen::VectorXd> normals;  // for  grad f = sum mu_i * normal_i, mu >= 0
  std::vector<double> slacks;
  for (int i = 0; i < n + m; ++i) {
    const double below = values[i] - lo[i];
    const double above = hi[i] - values[i];
    r.primal_violation = std::max({r.primal_violation, -below, -above});
    if (below <= active_tolerance) {
      normals.push_back(rows.row(i).transpose());
      slacks.push_back(below);
    }
    if (above <= active_tolerance) {
      normals.push_back(-rows.row(i).transpose());
      slacks.push_back(above);
    }
  }
  r.active = static_cast<int>(normals.size());
  const Eigen::VectorXd gradient = h * z + g;
  Eigen::MatrixXd a(n, r.active);
  for (int i = 0; i < r.active; ++i) a.col(i) = normals[static_cast<std::size_t>(i)];
  const Eigen::VectorXd mu = nonnegative_least_squares(a, gradient);
  const double scale = 1.0 + (h * z).norm() + g.norm();
  r.stationarity = (gradient - a * mu).norm() / scale;
  r.min_multiplier = r.active > 0 ? mu.minCoeff() : 0.0;
  for (int i = 0; i < r.active; ++i) {
    r.complementarity =
        std::max(r.complementarity, std::abs(mu[i] * slacks[static_cast<std::size_t>(i)]) / scale);
  }
  return r;
}

}  // namespace antisway::test
