// ActiveSetQpSolver::set_matrices (the QP rebuilt for a new rope): the same solutions as a solver
// built from the new matrices, and a bad matrix is refused with the old QP kept.
#include <gtest/gtest.h>

#include <random>

#include "control/active_set_qp_solver.hpp"
#include "control/crane_model.hpp"
#include "control/mpc_condenser.hpp"

namespace antisway::control {
namespace {

MpcCondenser condenser_at(double rope_length_m) {
  CraneParams p;
  p.rope_length_m = rope_length_m;
  return MpcCondenser(discretize_zoh(continuous_model(p), 0.024), OcpSettings{}, Limits{});
}

TEST(ActiveSetSetMatrices, SolvesAsASolverBuiltFromTheNewMatrices) {
  const MpcCondenser short_rope = condenser_at(1.5), long_rope = condenser_at(6.0);
  ActiveSetQpSolver rebuilt(short_rope.structure(), 100);
  ActiveSetQpSolver fresh(long_rope.structure(), 100);
  ASSERT_TRUE(rebuilt.set_matrices(long_rope.structure().H, long_rope.structure().G));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd g(5), lba(30), uba(30), za = Eigen::VectorXd::Zero(5), zb = za;
  int active = 0;
  for (int k = 0; k < 200; ++k) {
    const State x(3 * u(rng), 1.5 * u(rng), 0.3 * u(rng), u(rng));
    long_rope.update(x, 2.0 * u(rng), g, lba, uba);
    int ia = 0, ib = 0;
    ASSERT_EQ(rebuilt.solve(g, lba, uba, za, ia), SolveStatus::kOptimal);
    ASSERT_EQ(fresh.solve(g, lba, uba, zb, ib), SolveStatus::kOptimal);
    EXPECT_LT((za - zb).cwiseAbs().maxCoeff(), 1e-12);
    active += fresh.active_count() > 0;
  }
  EXPECT_GT(active, 20);
}

TEST(ActiveSetSetMatrices, RefusesABadMatrixAndKeepsTheOldQp) {
  const MpcCondenser c = condenser_at(1.5);
  ActiveSetQpSolver solver(c.structure(), 100);
  Eigen::VectorXd g(5), lba(30), uba(30), before = Eigen::VectorXd::Zero(5), after = before;
  c.update(State(0.0, 0.8, 0.1, 0.0), 1.0, g, lba, uba);
  int it = 0;
  solver.solve(g, lba, uba, before, it);
  Eigen::MatrixXd not_pd = c.structure().H;
  not_pd(2, 2) = -1.0;
  Eigen::MatrixXd non_finite = c.structure().H;
  non_finite(0, 0) = NAN;
  EXPECT_FALSE(solver.set_matrices(not_pd, c.structure().G));
  EXPECT_FALSE(solver.set_matrices(non_finite, c.structure().G));
  // G's entries too, an infinity as well as a NaN, anywhere in it.
  for (const double bad : {double(NAN), double(INFINITY), -double(INFINITY)}) {
    Eigen::MatrixXd g_bad = c.structure().G;
    g_bad(29, 4) = bad;
    EXPECT_FALSE(solver.set_matrices(c.structure().H, g_bad)) << bad;
    Eigen::MatrixXd h_bad = c.structure().H;
    h_bad(4, 1) = bad;
    EXPECT_FALSE(solver.set_matrices(h_bad, c.structure().G)) << bad;
  }
  EXPECT_FALSE(solver.set_matrices(Eigen::MatrixXd::Identity(4, 4), c.structure().G));
  EXPECT_FALSE(solver.set_matrices(c.structure().H, c.structure().G.topRows(29)));
  solver.forget_warm_start();  // the same path as the first solve: the same bits
  solver.solve(g, lba, uba, after, it);
  EXPECT_EQ(before, after);
}

}  // namespace
}  // namespace antisway::control
