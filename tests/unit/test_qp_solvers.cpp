// Both QP solvers on hand-computed problems, random problems and the paper's MPC problem;
// optimality is checked by an independent KKT test (kkt_check.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "control/active_set_qp_solver.hpp"
#include "control/crane_model.hpp"
#include "control/ipopt_qp_solver.hpp"
#include "control/mpc_condenser.hpp"
#include "kkt_check.hpp"

namespace antisway::control {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Ipopt is some 10x slower under the sanitizers: fewer cases there keep the run within minutes.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr int kIpoptCaseDivisor = 5;
#else
constexpr int kIpoptCaseDivisor = 1;
#endif

struct Problem {
  QpStructure qp;
  VectorXd g, lbA, ubA;
};

// min 1/2 |z|^2 - z1 - z2  s.t. z1 + z2 <= 1, z1 <= z1_max (a bound), z2 unbounded.
Problem two_variable_problem(double z1_max) {
  Problem p;
  p.qp.H = MatrixXd::Identity(2, 2);
  p.qp.G = MatrixXd::Ones(1, 2);
  p.qp.lb = VectorXd::Constant(2, -kInf);
  p.qp.ub = VectorXd(2);
  p.qp.ub << z1_max, kInf;
  p.g = VectorXd::Constant(2, -1.0);
  p.lbA = VectorXd::Constant(1, -kInf);
  p.ubA = VectorXd::Constant(1, 1.0);
  return p;
}

test::KktResult kkt(const Problem& p, const VectorXd& z, double active_tolerance = 1e-8) {
  return test::check_kkt(p.qp.H, p.g, p.qp.G, p.qp.lb, p.qp.ub, p.lbA, p.ubA, z, active_tolerance);
}

void expect_kkt(const Problem& p, const VectorXd& z, double tol = 1e-6) {
  const auto r = kkt(p, z);
  EXPECT_LE(r.primal_violation, tol);
  EXPECT_LE(r.stationarity, tol);
  EXPECT_LE(r.complementarity, tol);
  EXPECT_GE(r.min_multiplier, 0.0);
}

IpoptQpSolver::Options tight_ipopt() { return IpoptQpSolver::Options{}; }

TEST(ActiveSetQpSolver, HandComputedSolutions) {
  // Closed forms: without the bound z = (1/2, 1/2) on z1 + z2 = 1 (multiplier 1/2);
  // with z1 <= 0.2 also active z = (0.2, 0.8).
  for (double z1_max : {kInf, 0.2}) {
    Problem p = two_variable_problem(z1_max);
    ActiveSetQpSolver as(p.qp, 20);
    IpoptQpSolver ip(p.qp, tight_ipopt());
    VectorXd z = VectorXd::Zero(2);
    int it = 0;
    const double z1 = std::isinf(z1_max) ? 0.5 : 0.2;
    ASSERT_EQ(as.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kOptimal);
    EXPECT_NEAR(z[0], z1, 1e-12);
    EXPECT_NEAR(z[1], 1.0 - z1, 1e-12);
    z.setZero();
    ASSERT_EQ(ip.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kOptimal);
    EXPECT_NEAR(z[0], z1, 1e-7);
    EXPECT_NEAR(z[1], 1.0 - z1, 1e-7);
  }
}

TEST(ActiveSetQpSolver, UnconstrainedIsMinusHInverseG) {
  Problem p = two_variable_problem(kInf);
  p.qp.H << 4, 1, 1, 3;
  p.g << 1, 2;  // -H^-1 g = -(1/11) [3 -1; -1 4] [1; 2] = (-1/11, -7/11): inside the constraint
  ActiveSetQpSolver as(p.qp, 20);
  VectorXd z = VectorXd::Zero(2);
  int it = -1;
  ASSERT_EQ(as.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kOptimal);
  EXPECT_EQ(it, 0);
  EXPECT_NEAR(z[0], -1.0 / 11.0, 1e-15);
  EXPECT_NEAR(z[1], -7.0 / 11.0, 1e-15);
}

// Random strictly convex QPs with a known feasible point, some rows one-sided.
Problem random_problem(std::mt19937& rng, int n, int m) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rnd = [&](int r, int c) { return MatrixXd::NullaryExpr(r, c, [&] { return u(rng); }); };
  Problem p;
  const MatrixXd f = rnd(n, n);
  p.qp.H = f * f.transpose() + 0.05 * MatrixXd::Identity(n, n);
  p.qp.G = rnd(m, n);
  p.qp.lb = VectorXd::Constant(n, -1.0);
  p.qp.ub = VectorXd::Constant(n, 1.0);
  const VectorXd feasible = 0.9 * rnd(n, 1);
  const VectorXd at = p.qp.G * feasible;
  p.lbA = at - 0.3 * rnd(m, 1).cwiseAbs();
  p.ubA = at + 0.3 * rnd(m, 1).cwiseAbs();
  for (int i = 0; i < m; i += 3) p.lbA[i] = -kInf;
  p.g = 5.0 * rnd(n, 1);
  return p;
}

TEST(ActiveSetQpSolver, RandomProblemsMeetKktAndAgreeWithIpopt) {
  std::mt19937 rng(7);
  int constrained = 0;
  for (int trial = 0; trial < 300 / kIpoptCaseDivisor; ++trial) {
    const Problem p = random_problem(rng, 5, 12);
    ActiveSetQpSolver as(p.qp, 100);
    IpoptQpSolver ip(p.qp, tight_ipopt());
    VectorXd za = VectorXd::Zero(5), zi = VectorXd::Zero(5);
    int it = 0;
    ASSERT_EQ(as.solve(p.g, p.lbA, p.ubA, za, it), SolveStatus::kOptimal) << "trial " << trial;
    constrained += it > 0;
    expect_kkt(p, za, 1e-9);
    ASSERT_EQ(ip.solve(p.g, p.lbA, p.ubA, zi, it), SolveStatus::kOptimal) << "trial " << trial;
    EXPECT_LE((za - zi).lpNorm<Eigen::Infinity>(), 1e-6) << "trial " << trial;
  }
  EXPECT_GT(constrained, 250 / kIpoptCaseDivisor);  // the test exercises the active-set machinery
}

TEST(ActiveSetQpSolver, WarmStartFromPreviousActiveSetNeedsNoChanges) {
  std::mt19937 rng(11);
  const Problem p = random_problem(rng, 5, 12);
  ActiveSetQpSolver as(p.qp, 100);
  VectorXd z1 = VectorXd::Zero(5), z2 = VectorXd::Zero(5);
  int it1 = 0, it2 = -1;
  ASSERT_EQ(as.solve(p.g, p.lbA, p.ubA, z1, it1), SolveStatus::kOptimal);
  ASSERT_GT(it1, 0);
  ASSERT_EQ(as.solve(p.g, p.lbA, p.ubA, z2, it2), SolveStatus::kOptimal);
  EXPECT_EQ(it2, 0);
  EXPECT_LE((z1 - z2).lpNorm<Eigen::Infinity>(), 1e-12);
  as.forget_warm_start();
  ASSERT_EQ(as.solve(p.g, p.lbA, p.ubA, z2, it2), SolveStatus::kOptimal);
  EXPECT_EQ(it2, it1);
}

TEST(QpSolvers, IterationCapReturnsIterationLimitWithBoundFeasiblePoint) {
  std::mt19937 rng(3);
  int capped = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Problem p = random_problem(rng, 5, 12);
    ActiveSetQpSolver reference(p.qp, 100);
    VectorXd z = VectorXd::Zero(5);
    int needed = 0;
    ASSERT_EQ(reference.solve(p.g, p.lbA, p.ubA, z, needed), SolveStatus::kOptimal);
    if (needed < 2) continue;
    ++capped;
    ActiveSetQpSolver as(p.qp, needed - 1);
    int it = 0;
    z.setConstant(std::numeric_limits<double>::quiet_NaN());
    EXPECT_EQ(as.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kIterationLimit);
    EXPECT_LE(it, needed - 1);
    EXPECT_TRUE(z.allFinite());
    EXPECT_TRUE((z.array() >= p.qp.lb.array()).all() && (z.array() <= p.qp.ub.array()).all());
  }
  EXPECT_GT(capped, 10);

  const Problem p = random_problem(rng, 5, 12);
  IpoptQpSolver ip(p.qp, IpoptQpSolver::Options{2, 1e-13});
  VectorXd z = VectorXd::Constant(5, 0.5);
  int it = 0;
  EXPECT_EQ(ip.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kIterationLimit);
  EXPECT_TRUE((z.array() >= p.qp.lb.array()).all() && (z.array() <= p.qp.ub.array()).all());
}

TEST(QpSolvers, NonFiniteDataGivesStatus) {
  Problem p = two_variable_problem(0.2);
  ActiveSetQpSolver as(p.qp, 20);
  IpoptQpSolver ip(p.qp, tight_ipopt());
  VectorXd z = VectorXd::Zero(2);
  int it = 0;
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), kInf}) {
    VectorXd g = p.g;
    g[1] = bad;
    EXPECT_EQ(as.solve(g, p.lbA, p.ubA, z, it), SolveStatus::kNonFiniteInput);
    EXPECT_EQ(ip.solve(g, p.lbA, p.ubA, z, it), SolveStatus::kNonFiniteInput);
  }
  VectorXd nan_bound = p.ubA;
  nan_bound[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(as.solve(p.g, p.lbA, nan_bound, z, it), SolveStatus::kNonFiniteInput);
  EXPECT_EQ(ip.solve(p.g, p.lbA, nan_bound, z, it), SolveStatus::kNonFiniteInput);
  const VectorXd wrong_size = VectorXd::Zero(3);
  EXPECT_EQ(as.solve(wrong_size, p.lbA, p.ubA, z, it), SolveStatus::kSolverError);
}

TEST(QpSolvers, InfeasibleProblemIsReported) {
  // z1 + z2 >= 3 with z1 <= 0.2 and z2 <= 1 cannot hold.
  Problem p = two_variable_problem(0.2);
  p.qp.ub[1] = 1.0;
  p.lbA[0] = 3.0;
  p.ubA[0] = kInf;
  ActiveSetQpSolver as(p.qp, 20);
  IpoptQpSolver ip(p.qp, tight_ipopt());
  VectorXd z = VectorXd::Zero(2);
  int it = 0;
  EXPECT_EQ(as.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kInfeasible);
  EXPECT_TRUE((z.array() <= p.qp.ub.array()).all());
  z.setZero();
  const SolveStatus s = ip.solve(p.g, p.lbA, p.ubA, z, it);
  EXPECT_NE(s, SolveStatus::kOptimal);
  // Crossed general bounds are infeasible before any iteration.
  p.lbA[0] = 2.0;
  p.ubA[0] = 1.0;
  EXPECT_EQ(as.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kInfeasible);
  EXPECT_EQ(ip.solve(p.g, p.lbA, p.ubA, z, it), SolveStatus::kInfeasible);
}

TEST(ActiveSetQpSolver, RejectsBadStructure) {
  Problem p = two_variable_problem(0.2);
  p.qp.H << 1, 0, 0, -1;  // indefinite
  EXPECT_THROW(ActiveSetQpSolver(p.qp, 10), std::invalid_argument);
  p = two_variable_problem(0.2);
  p.qp.lb[0] = 1.0;  // lb > ub
  EXPECT_THROW(ActiveSetQpSolver(p.qp, 10), std::invalid_argument);
  p = two_variable_problem(0.2);
  p.qp.G = MatrixXd::Ones(1, 3);
  EXPECT_THROW(ActiveSetQpSolver(p.qp, 10), std::invalid_argument);
  EXPECT_THROW(IpoptQpSolver(p.qp, tight_ipopt()), std::invalid_argument);
}

// The paper's problem (Table I, Ts = 0.024 s, Np = 30, Nc = 5) on random states.
TEST(QpSolvers, AgreeOnThePapersMpcProblemForRandomStates) {
  const DiscreteModel model = discretize_zoh(continuous_model(CraneParams{}), 0.024);
  const MpcCondenser condenser(model, OcpSettings{}, Limits{});
  const QpStructure& qp = condenser.structure();
  ActiveSetQpSolver as(qp, 100);
  IpoptQpSolver ip(qp, tight_ipopt());
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> pos(-5, 5), vel(-1.6, 1.6), ang(-0.3, 0.3),
      rate(-0.6, 0.6), ref(-2.5, 2.5);
  VectorXd g(5), lbA(30), ubA(30), za = VectorXd::Zero(5), zi = VectorXd::Zero(5);
  int optimal = 0, force_bound_active = 0, velocity_bound_active = 0;
  double worst_difference_n = 0.0;
  constexpr int kStates = 2000 / kIpoptCaseDivisor;  // Ipopt takes a few ms per solve
  for (int trial = 0; trial < kStates; ++trial) {
    const State x(pos(rng), vel(rng), ang(rng), rate(rng));
    condenser.update(x, ref(rng), g, lbA, ubA);
    int it_a = 0, it_i = 0;
    const SolveStatus sa = as.solve(g, lbA, ubA, za, it_a);
    const SolveStatus si = ip.solve(g, lbA, ubA, zi, it_i);
    ASSERT_EQ(sa, si) << "trial " << trial;
    if (sa != SolveStatus::kOptimal) continue;
    ++optimal;
    const Problem p{qp, g, lbA, ubA};
    const auto r = kkt(p, za, 1e-9);
    EXPECT_LE(r.stationarity, 1e-9);
    EXPECT_LE(r.primal_violation, 1e-9);
    EXPECT_LE(r.complementarity, 1e-9);
    force_bound_active += ((za - qp.lb).minCoeff() < 1e-9) || ((qp.ub - za).minCoeff() < 1e-9);
    const VectorXd v = qp.G * za;
    velocity_bound_active += ((v - lbA).minCoeff() < 1e-9) || ((ubA - v).minCoeff() < 1e-9);
    // Forces in N relative to the force scale (1 kN): |dU| <= 1e-6 * 1000 N.
    const double diff_n = condenser.force_scale_n() * (za - zi).lpNorm<Eigen::Infinity>();
    worst_difference_n = std::max(worst_difference_n, diff_n);
    EXPECT_LE(diff_n, 1e-6 * condenser.force_scale_n()) << "trial " << trial;
  }
  EXPECT_GT(optimal, kStates * 9 / 10);
  EXPECT_GT(force_bound_active, kStates / 10);
  EXPECT_GT(velocity_bound_active, kStates / 20);
  RecordProperty("worst_difference_n", std::to_string(worst_difference_n));
  std::printf("worst |U_active_set - U_ipopt| = %.3g N over %d optimal solves\n",
              worst_difference_n, optimal);
}

}  // namespace
}  // namespace antisway::control
