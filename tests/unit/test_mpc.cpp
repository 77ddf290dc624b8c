// The MPC against an independent formulation of the OCP (7)-(9): prediction matrices built here
// by simulating the discrete model step by step, cost assembled in newtons, optimality checked
// by the closed form (unconstrained) or the KKT conditions (kkt_check.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "control/crane_model.hpp"
#include "control/mpc.hpp"
#include "control/mpc_condenser.hpp"
#include "kkt_check.hpp"

namespace antisway::control {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Predicted payload velocity y, sway rate and cart velocity at k+1..k+Np as free response plus
// S * U (U in N, inputs after Nc held).
struct Prediction {
  VectorXd y, sway_rate, cart_vel, sway;
  MatrixXd Sy, St, Sv, Sa;
};

void simulate(const DiscreteModel& m, const State& x0, const VectorXd& u, int np, VectorXd& y,
              VectorXd& sway_rate, VectorXd& cart_vel, VectorXd& sway) {
  State x = x0;
  y.resize(np);
  sway_rate.resize(np);
  cart_vel.resize(np);
  sway.resize(np);
  for (int i = 0; i < np; ++i) {
    x = m.Ad * x + m.Bd * u[std::min<Eigen::Index>(i, u.size() - 1)];
    y[i] = m.C * x;
    sway_rate[i] = x[kThetaDot];
    cart_vel[i] = x[kCartVel];
    sway[i] = x[kTheta];
  }
}

Prediction predict(const MpcConfig& c, const State& x) {
  const DiscreteModel m = discretize_zoh(continuous_model(c.model), c.period_s);
  const int np = c.prediction_horizon, nc = c.control_horizon;
  Prediction p;
  simulate(m, x, VectorXd::Zero(nc), np, p.y, p.sway_rate, p.cart_vel, p.sway);
  p.Sy.resize(np, nc);
  p.St.resize(np, nc);
  p.Sv.resize(np, nc);
  p.Sa.resize(np, nc);
  for (int j = 0; j < nc; ++j) {
    VectorXd y, t, v, a;
    simulate(m, State::Zero(), VectorXd::Unit(nc, j), np, y, t, v, a);
    p.Sy.col(j) = y;
    p.St.col(j) = t;
    p.Sv.col(j) = v;
    p.Sa.col(j) = a;
  }
  return p;
}

// Cost (7) = 1/2 U'HU + g'U + const, in newtons.
struct NewtonQp {
  MatrixXd H, G;
  VectorXd g, lb, ub, lbA, ubA;
};

NewtonQp newton_qp(const MpcConfig& c, const State& x, double w) {
  const Prediction p = predict(c, x);
  const int nc = c.control_horizon;
  NewtonQp q;
  // Cost (7), plus the optional sway-angle term lambda_theta * sum theta(k+i)^2 (0 in the paper).
  q.H = 2.0 * (p.Sy.transpose() * p.Sy + c.weight_sway_rate * p.St.transpose() * p.St +
               c.weight_sway_angle * p.Sa.transpose() * p.Sa +
               c.weight_force * MatrixXd::Identity(nc, nc));
  q.g = 2.0 * p.Sy.transpose() * (p.y.array() - w).matrix() +
        2.0 * c.weight_sway_rate * p.St.transpose() * p.sway_rate +
        2.0 * c.weight_sway_angle * p.Sa.transpose() * p.sway;
  q.G = p.Sv;
  q.lb = VectorXd::Constant(nc, c.limits.force_min_n);
  q.ub = VectorXd::Constant(nc, c.limits.force_max_n);
  q.lbA = (c.limits.cart_velocity_min_mps - p.cart_vel.array()).matrix();
  q.ubA = (c.limits.cart_velocity_max_mps - p.cart_vel.array()).matrix();
  return q;
}

VectorXd forces(const MpcPlan& plan) {
  VectorXd u(plan.control_horizon);
  for (int i = 0; i < plan.control_horizon; ++i) u[i] = plan.forces_n[static_cast<std::size_t>(i)];
  return u;
}

MpcConfig paper_config(QpSolverKind solver) {
  MpcConfig c;  // defaults are the paper's Table I, (10)-(11), weights, Ts, Np, Nc
  c.solver = solver;
  return c;
}

void expect_kkt(const MpcConfig& c, const State& x, double w, const MpcPlan& plan) {
  const NewtonQp q = newton_qp(c, x, w);
  // Active within 1e-6 N or 1e-9 m/s; tolerances relative to the gradient's size.
  const auto r = test::check_kkt(q.H, q.g, q.G, q.lb, q.ub, q.lbA, q.ubA, forces(plan), 1e-6);
  EXPECT_LE(r.stationarity, 1e-6);
  EXPECT_LE(r.primal_violation, 1e-6);
  EXPECT_LE(r.complementarity, 1e-6);
}

class MpcBothSolvers : public ::testing::TestWithParam<QpSolverKind> {};

TEST_P(MpcBothSolvers, UnconstrainedEqualsClosedForm) {
  MpcConfig c = paper_config(GetParam());
  c.limits = Limits{-kInf, kInf, -kInf, kInf};
  Mpc mpc(c);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const State x(3 * u(rng), u(rng), 0.2 * u(rng), 0.5 * u(rng));
    const double w = 1.5 * u(rng);
    MpcPlan plan;
    ASSERT_EQ(mpc.step(x, w, plan), SolveStatus::kOptimal);
    const NewtonQp q = newton_qp(c, x, w);
    const VectorXd expected = -q.H.llt().solve(q.g);
    EXPECT_LE((forces(plan) - expected).lpNorm<Eigen::Infinity>(),
              1e-6 * std::max(1.0, expected.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
  }
}

TEST_P(MpcBothSolvers, SwayAngleWeightEqualsClosedForm) {
  MpcConfig c = paper_config(GetParam());
  c.limits = Limits{-kInf, kInf, -kInf, kInf};
  c.weight_sway_angle = 2.0;
  c.prediction_horizon = 60;
  c.control_horizon = 8;
  Mpc mpc(c);
  const State x(0.0, 0.8, -0.05, 0.1);
  MpcPlan plan;
  ASSERT_EQ(mpc.step(x, 0.0, plan), SolveStatus::kOptimal);
  const NewtonQp q = newton_qp(c, x, 0.0);
  const VectorXd expected = -q.H.llt().solve(q.g);
  EXPECT_LE((forces(plan) - expected).lpNorm<Eigen::Infinity>(),
            1e-6 * std::max(1.0, expected.lpNorm<Eigen::Infinity>()));
  // The term matters: without it the optimum differs.
  MpcConfig c0 = c;
  c0.weight_sway_angle = 0.0;
  const NewtonQp q0 = newton_qp(c0, x, 0.0);
  EXPECT_GT((forces(plan) + q0.H.llt().solve(q0.g)).lpNorm<Eigen::Infinity>(), 1.0);
}

TEST_P(MpcBothSolvers, TerminalPenaltyEqualsClosedForm) {
  // Terminal penalty W (v^2 + (l th')^2 + (l wn th)^2) at step k, added by hand to cost (7):
  // H += 2W (Sv_k'Sv_k + l^2 St_k'St_k + (l wn)^2 Sa_k'Sa_k), g likewise with the free response.
  MpcConfig c = paper_config(GetParam());
  c.limits = Limits{-kInf, kInf, -kInf, kInf};
  c.prediction_horizon = 60;
  c.control_horizon = 8;
  c.terminal_step = 40;
  c.terminal_weight = 25.0;
  Mpc mpc(c);
  const State x(0.0, 0.8, -0.05, 0.1);
  MpcPlan plan;
  ASSERT_EQ(mpc.step(x, 0.0, plan), SolveStatus::kOptimal);
  MpcConfig c0 = c;
  c0.terminal_weight = 0.0;
  NewtonQp q = newton_qp(c0, x, 0.0);
  const Prediction p = predict(c0, x);
  const int k = c.terminal_step - 1;
  const double l = c.model.rope_length_m;
  const double lw = l * std::sqrt(c.model.gravity_mps2 / l);  // l wn, wn = sqrt(g / l)
  const double w = c.terminal_weight;
  q.H += 2.0 * w *
         (p.Sv.row(k).transpose() * p.Sv.row(k) + l * l * p.St.row(k).transpose() * p.St.row(k) +
          lw * lw * p.Sa.row(k).transpose() * p.Sa.row(k));
  q.g +=
      2.0 * w *
      (p.Sv.row(k).transpose() * p.cart_vel[k] + l * l * p.St.row(k).transpose() * p.sway_rate[k] +
       lw * lw * p.Sa.row(k).transpose() * p.sway[k]);
  const VectorXd expected = -q.H.llt().solve(q.g);
  EXPECT_LE((forces(plan) - expected).lpNorm<Eigen::Infinity>(),
            1e-6 * std::max(1.0, expected.lpNorm<Eigen::Infinity>()));
  const NewtonQp without = newton_qp(c0, x, 0.0);
  EXPECT_GT((forces(plan) + without.H.llt().solve(without.g)).lpNorm<Eigen::Infinity>(), 1.0);
}

TEST_P(MpcBothSolvers, ForceReferenceEqualsClosedFormAndHoldsTheSpeed) {
  // lambda_u (u - k w)^2 instead of lambda_u u^2 adds -2 lambda_u k w to g (closed form). At the
  // reference speed with the load still, u = k w on every move costs nothing when k is the
  // model's viscous friction (20 Ns/m on the paper's crane): the plan holds the speed exactly.
  // Without it the plan lowers its first forces and leaves the speed to the last, held move.
  MpcConfig c = paper_config(GetParam());
  c.limits = Limits{-kInf, kInf, -kInf, kInf};
  c.weight_force = 1e-4;  // large enough that the offset shows
  c.force_reference_ns_per_m = c.model.cart_viscous_friction_ns_per_m;
  Mpc mpc(c);
  const State cruising(0.0, 0.8, 0.0, 0.0);
  MpcPlan plan;
  ASSERT_EQ(mpc.step(cruising, 0.8, plan), SolveStatus::kOptimal);
  const double hold_n = 0.8 * c.model.cart_viscous_friction_ns_per_m;  // 16 N
  for (int i = 0; i < plan.control_horizon; ++i) {
    EXPECT_NEAR(plan.forces_n[static_cast<std::size_t>(i)], hold_n, 1e-6) << i;
  }
  EXPECT_NEAR(plan.cart_velocity_next_mps, 0.8, 1e-9);
  // Against the closed form from another state.
  const State x(0.0, 0.5, -0.05, 0.1);
  ASSERT_EQ(mpc.step(x, 0.8, plan), SolveStatus::kOptimal);
  MpcConfig c0 = c;
  c0.force_reference_ns_per_m = 0.0;
  NewtonQp q = newton_qp(c0, x, 0.8);
  q.g.array() -= 2.0 * c.weight_force * c.force_reference_ns_per_m * 0.8;
  const VectorXd expected = -q.H.llt().solve(q.g);
  EXPECT_LE((forces(plan) - expected).lpNorm<Eigen::Infinity>(),
            1e-6 * std::max(1.0, expected.lpNorm<Eigen::Infinity>()));
  Mpc paper(c0);
  ASSERT_EQ(paper.step(cruising, 0.8, plan), SolveStatus::kOptimal);
  EXPECT_LT(plan.force_n, hold_n - 0.5);
}

TEST_P(MpcBothSolvers, SmallReferenceWithPaperLimitsIsUnconstrained) {
  const MpcConfig c = paper_config(GetParam());
  Mpc mpc(c);
  MpcPlan plan;
  ASSERT_EQ(mpc.step(State::Zero(), 0.05, plan), SolveStatus::kOptimal);
  const NewtonQp q = newton_qp(c, State::Zero(), 0.05);
  const VectorXd expected = -q.H.llt().solve(q.g);
  ASSERT_LT(expected.cwiseAbs().maxCoeff(), 0.9 * c.limits.force_max_n);
  EXPECT_LE((forces(plan) - expected).lpNorm<Eigen::Infinity>(), 1e-6 * 1000.0);
}

// From rest towards w = 1 the paper's weights ask for more than the cart velocity bound allows:
// the unconstrained plan (closed form here) would exceed 1.2 m/s within the horizon, so the
// velocity bound shapes the first plan (the force bound does not: the unconstrained first force
// is about 480 N).
TEST_P(MpcBothSolvers, FromRestTheVelocityBoundShapesTheFirstPlan) {
  const MpcConfig c = paper_config(GetParam());
  Mpc mpc(c);
  const State rest = State::Zero();
  const NewtonQp q = newton_qp(c, rest, 1.0);
  const VectorXd unconstrained = -q.H.llt().solve(q.g);
  ASSERT_GT((q.G * unconstrained - q.ubA).maxCoeff(), 0.01);
  MpcPlan plan;
  ASSERT_EQ(mpc.step(rest, 1.0, plan), SolveStatus::kOptimal);
  expect_kkt(c, rest, 1.0, plan);
  EXPECT_NEAR((q.G * forces(plan) - q.ubA).maxCoeff(), 0.0, 1e-9);
  EXPECT_GT(plan.force_n, 0.0);
  EXPECT_LT(plan.force_n, c.limits.force_max_n);
}

// Reversing (payload and cart at 1 m/s, w = -1) needs more braking than u_min allows.
TEST_P(MpcBothSolvers, ReversalMakesTheForceBoundActive) {
  const MpcConfig c = paper_config(GetParam());
  Mpc mpc(c);
  const State moving(0.0, 1.0, 0.0, 0.0);
  MpcPlan plan;
  ASSERT_EQ(mpc.step(moving, -1.0, plan), SolveStatus::kOptimal);
  EXPECT_NEAR(plan.force_n, c.limits.force_min_n, 1e-6 * 1000.0);
  expect_kkt(c, moving, -1.0, plan);
}

// Closed loop on the linear model towards w = 2 m/s: the cart velocity bound 1.2 m/s must become
// active in the predictions and hold; KKT at every step.
TEST_P(MpcBothSolvers, LargeReferenceMakesTheVelocityBoundActive) {
  const MpcConfig c = paper_config(GetParam());
  Mpc mpc(c);
  const DiscreteModel m = discretize_zoh(continuous_model(c.model), c.period_s);
  State x = State::Zero();
  int velocity_bound_active = 0;
  for (int k = 0; k < 150; ++k) {
    MpcPlan plan;
    ASSERT_EQ(mpc.step(x, 2.0, plan), SolveStatus::kOptimal) << "step " << k;
    expect_kkt(c, x, 2.0, plan);
    const Prediction p = predict(c, x);
    const VectorXd v = p.cart_vel + p.Sv * forces(plan);
    EXPECT_LE(v.maxCoeff(), c.limits.cart_velocity_max_mps + 1e-9);
    velocity_bound_active += v.maxCoeff() > c.limits.cart_velocity_max_mps - 1e-9;
    x = m.Ad * x + m.Bd * plan.force_n;
  }
  EXPECT_GT(velocity_bound_active, 50);
  EXPECT_NEAR(x[kCartVel], 1.2, 1e-3);
}

TEST_P(MpcBothSolvers, RandomStatesMeetKkt) {
  const MpcConfig c = paper_config(GetParam());
  Mpc mpc(c);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const State x(5 * u(rng), 1.1 * u(rng), 0.3 * u(rng), 0.6 * u(rng));
    const double w = 2.0 * u(rng);
    MpcPlan plan;
    ASSERT_EQ(mpc.step(x, w, plan), SolveStatus::kOptimal) << "trial " << trial;
    expect_kkt(c, x, w, plan);
  }
}

TEST_P(MpcBothSolvers, PlanPredictsCartVelocityPerSubstep) {
  const MpcConfig c = paper_config(GetParam());
  Mpc mpc(c);
  const State x(0.3, 0.4, 0.05, -0.1);
  MpcPlan plan;
  ASSERT_EQ(mpc.step(x, 1.0, plan), SolveStatus::kOptimal);
  ASSERT_EQ(plan.substeps, 24);
  ASSERT_EQ(plan.control_horizon, 5);
  const DiscreteModel fine = discretize_zoh(continuous_model(c.model), 0.001);
  State s = x;
  for (int j = 0; j < plan.substeps; ++j) {
    s = fine.Ad * s + fine.Bd * plan.force_n;
    EXPECT_NEAR(plan.substep_cart_velocity_mps[static_cast<std::size_t>(j)], s[kCartVel], 1e-12);
  }
  const DiscreteModel coarse = discretize_zoh(continuous_model(c.model), c.period_s);
  EXPECT_NEAR(plan.cart_velocity_next_mps, (coarse.Ad * x + coarse.Bd * plan.force_n)[kCartVel],
              1e-12);
  EXPECT_NEAR(plan.substep_cart_velocity_mps[23], plan.cart_velocity_next_mps, 1e-12);
  EXPECT_EQ(plan.force_n, plan.forces_n[0]);
}

TEST_P(MpcBothSolvers, NonFiniteInputGivesStatusWithoutSolving) {
  Mpc mpc(paper_config(GetParam()));
  MpcPlan plan;
  plan.force_n = 123.0;
  EXPECT_EQ(mpc.step(State(0, kNan, 0, 0), 1.0, plan), SolveStatus::kNonFiniteInput);
  EXPECT_EQ(plan.status, SolveStatus::kNonFiniteInput);
  EXPECT_EQ(plan.force_n, 0.0);
  EXPECT_EQ(plan.iterations, 0);
  EXPECT_EQ(mpc.step(State(0, 0, kInf, 0), 1.0, plan), SolveStatus::kNonFiniteInput);
  EXPECT_EQ(mpc.step(State::Zero(), kNan, plan), SolveStatus::kNonFiniteInput);
  // The controller still works afterwards.
  EXPECT_EQ(mpc.step(State::Zero(), 1.0, plan), SolveStatus::kOptimal);
}

// A cart far beyond the velocity limit cannot be brought back within one period: the QP is
// infeasible; the force must still be finite and within the force bounds.
TEST_P(MpcBothSolvers, InfeasibleStateGivesStatusAndABoundedForce) {
  const MpcConfig c = paper_config(GetParam());
  Mpc mpc(c);
  MpcPlan plan;
  const SolveStatus s = mpc.step(State(0, 5.0, 0, 0), 0.0, plan);
  EXPECT_NE(s, SolveStatus::kOptimal);
  EXPECT_EQ(plan.status, s);
  EXPECT_TRUE(std::isfinite(plan.force_n));
  EXPECT_GE(plan.force_n, c.limits.force_min_n);
  EXPECT_LE(plan.force_n, c.limits.force_max_n);
  EXPECT_EQ(mpc.step(State::Zero(), 1.0, plan), SolveStatus::kOptimal);
}

// With the soft sway limit the velocity rows are soft too: the same state gives an optimal,
// braking plan (the slack takes the part of the violation the force cannot remove).
TEST_P(MpcBothSolvers, SoftLimitsKeepEverySolveFeasible) {
  MpcConfig c = paper_config(GetParam());
  c.limits.sway_max_deg = 3.0;
  Mpc mpc(c);
  MpcPlan plan;
  EXPECT_EQ(mpc.step(State(0, 5.0, 0, 0), 0.0, plan), SolveStatus::kOptimal);
  EXPECT_LT(plan.force_n, 0.0);
  EXPECT_GE(plan.force_n, c.limits.force_min_n);
  // A load swung 10 deg (beyond 3 deg) at rest: still optimal.
  EXPECT_EQ(mpc.step(State(0, 0, 10.0 * M_PI / 180.0, 0), 0.0, plan), SolveStatus::kOptimal);
  EXPECT_EQ(mpc.step(State::Zero(), 1.0, plan), SolveStatus::kOptimal);
}

// The soft rows against the model simulated step by step: rows 2 Np .. 4 Np - 1 of G times the
// forces are the forced sway angle, the bounds theta_max minus the free sway angle; the two
// slack columns are -1 / +1 on their row groups.
TEST(MpcCondenser, SoftSwayRowsAreThePredictedSwayAngle) {
  const MpcConfig c = paper_config(QpSolverKind::kActiveSet);
  const DiscreteModel m = discretize_zoh(continuous_model(c.model), c.period_s);
  OcpSettings o{c.prediction_horizon, c.control_horizon, c.weight_sway_rate, c.weight_force,
                c.weight_sway_angle};
  Limits limits = c.limits;
  limits.sway_max_deg = 2.0;
  const MpcCondenser soft(m, o, limits);
  const int np = c.prediction_horizon, nc = c.control_horizon;
  ASSERT_EQ(soft.num_variables(), nc + 2);
  ASSERT_EQ(soft.num_moves(), nc);
  ASSERT_EQ(soft.num_general_constraints(), 4 * np);
  VectorXd u(nc);
  for (int i = 0; i < nc; ++i) u[i] = 150.0 * (i + 1) - 400.0;
  const State x0(0.1, 0.3, 0.02, -0.05);
  VectorXd y, sr, cv, sway, y0, sr0, cv0, sway0;
  simulate(m, x0, u, np, y, sr, cv, sway);
  simulate(m, x0, VectorXd::Zero(1), np, y0, sr0, cv0, sway0);
  VectorXd z = VectorXd::Zero(nc + 2);
  z.head(nc) = u / soft.force_scale_n();
  const VectorXd gz = soft.structure().G * z;
  VectorXd g(nc + 2), lbA(4 * np), ubA(4 * np);
  soft.update(x0, 0.0, g, lbA, ubA);
  const double max_rad = 2.0 * M_PI / 180.0;
  for (int i = 0; i < np; ++i) {
    EXPECT_NEAR(gz[2 * np + i], sway[i] - sway0[i], 1e-9) << i;
    EXPECT_NEAR(gz[3 * np + i], sway[i] - sway0[i], 1e-9) << i;
    EXPECT_NEAR(gz[i], cv[i] - cv0[i], 1e-9) << i;
    EXPECT_NEAR(ubA[2 * np + i], max_rad - sway0[i], 1e-9) << i;
    EXPECT_NEAR(lbA[3 * np + i], -max_rad - sway0[i], 1e-9) << i;
    EXPECT_NEAR(ubA[i], c.limits.cart_velocity_max_mps - cv0[i], 1e-9) << i;
    EXPECT_NEAR(lbA[np + i], c.limits.cart_velocity_min_mps - cv0[i], 1e-9) << i;
    EXPECT_EQ(lbA[i], -kInf);
    EXPECT_EQ(ubA[3 * np + i], kInf);
    EXPECT_EQ(soft.structure().G(i, nc), -1.0);
    EXPECT_EQ(soft.structure().G(np + i, nc), 1.0);
    EXPECT_EQ(soft.structure().G(2 * np + i, nc + 1), -1.0);
    EXPECT_EQ(soft.structure().G(3 * np + i, nc + 1), 1.0);
  }
  EXPECT_EQ(soft.structure().lb[nc], 0.0);
  EXPECT_EQ(soft.structure().lb[nc + 1], 0.0);
  // Off (0): the paper's QP, unchanged.
  const MpcCondenser hard(m, o, c.limits);
  EXPECT_EQ(hard.num_variables(), nc);
  EXPECT_EQ(hard.num_general_constraints(), np);
}

TEST_P(MpcBothSolvers, WarmStartAndResetGiveTheSameOptimum) {
  const MpcConfig c = paper_config(GetParam());
  Mpc warm(c), cold(c);
  const DiscreteModel m = discretize_zoh(continuous_model(c.model), c.period_s);
  State x = State::Zero();
  for (int k = 0; k < 60; ++k) {
    const double w = k < 30 ? 1.0 : 0.0;
    MpcPlan a, b;
    ASSERT_EQ(warm.step(x, w, a), SolveStatus::kOptimal);
    cold.reset();
    ASSERT_EQ(cold.step(x, w, b), SolveStatus::kOptimal);
    EXPECT_LE((forces(a) - forces(b)).lpNorm<Eigen::Infinity>(), 1e-6 * 1000.0) << "step " << k;
    x = m.Ad * x + m.Bd * a.force_n;
  }
}

INSTANTIATE_TEST_SUITE_P(Solvers, MpcBothSolvers,
                         ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kIpopt),
                         [](const auto& info) {
                           return info.param == QpSolverKind::kIpopt ? std::string("Ipopt")
                                                                     : std::string("ActiveSet");
                         });

TEST(Mpc, IterationCapGivesIterationLimitAndABoundedForce) {
  MpcConfig c = paper_config(QpSolverKind::kActiveSet);
  c.max_iterations = 1;
  Mpc mpc(c);
  MpcPlan plan;
  // Reversing needs several active-set changes (the force bound and velocity rows).
  EXPECT_EQ(mpc.step(State(0.0, 1.0, 0.0, 0.0), -1.0, plan), SolveStatus::kIterationLimit);
  EXPECT_GE(plan.force_n, c.limits.force_min_n);
  EXPECT_LE(plan.force_n, c.limits.force_max_n);
}

TEST(Mpc, RejectsImpossibleConfigs) {
  auto expect_rejected = [](auto edit) {
    MpcConfig c;
    edit(c);
    EXPECT_THROW(Mpc{c}, std::invalid_argument);
  };
  expect_rejected([](MpcConfig& c) { c.control_horizon = 31; });
  expect_rejected([](MpcConfig& c) { c.control_horizon = 0; });
  expect_rejected([](MpcConfig& c) { c.prediction_horizon = 0; });
  expect_rejected([](MpcConfig& c) { c.period_s = 0.0; });
  expect_rejected([](MpcConfig& c) { c.substep_period_s = 0.007; });   // 24 ms not a multiple
  expect_rejected([](MpcConfig& c) { c.substep_period_s = 0.0001; });  // 240 sub-steps
  expect_rejected([](MpcConfig& c) { c.weight_force = 0.0; });
  expect_rejected([](MpcConfig& c) { c.weight_sway_rate = -1.0; });
  expect_rejected([](MpcConfig& c) { c.limits.force_min_n = 2000.0; });
  expect_rejected([](MpcConfig& c) { c.limits.cart_velocity_max_mps = -2.0; });
  expect_rejected([](MpcConfig& c) { c.max_iterations = 0; });
  expect_rejected([](MpcConfig& c) { c.model.cart_mass_kg = -1.0; });
}

TEST(SolveStatus, HasNames) {
  EXPECT_STREQ(to_string(SolveStatus::kOptimal), "optimal");
  EXPECT_STREQ(to_string(SolveStatus::kIterationLimit), "iteration-limit");
  EXPECT_STREQ(to_string(SolveStatus::kNonFiniteInput), "non-finite-input");
}

}  // namespace
}  // namespace antisway::control
