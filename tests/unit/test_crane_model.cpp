// Tests of the continuous model (A, B, C) against equation (1) of the paper, solved independently
// here as a 2x2 linear system, and of the ZOH discretisation against a fine RK4 integration.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "control/crane_model.hpp"
#include "control/crane_params.hpp"

namespace antisway::control {
namespace {

struct Accelerations {
  double cart_mps2;
  double theta_rad_s2;
};

// Equation (1):
//   (mp + mc) x'' + mp l th''              = u - Cc x'
//   mp x''        + mp l th''              = -(Cp / l) th' - mp g th
// solved by Cramer's rule, without reusing anything from crane_model.cpp.
Accelerations solve_equation_1(const CraneParams& p, const State& x, double u) {
  const double m11 = p.payload_mass_kg + p.cart_mass_kg;
  const double m12 = p.payload_mass_kg * p.rope_length_m;
  const double m21 = p.payload_mass_kg;
  const double m22 = p.payload_mass_kg * p.rope_length_m;
  const double r1 = u - p.cart_viscous_friction_ns_per_m * x(kCartVel);
  const double r2 = -(p.rope_damping_nms_per_rad / p.rope_length_m) * x(kThetaDot) -
                    p.payload_mass_kg * p.gravity_mps2 * x(kTheta);
  const double det = m11 * m22 - m12 * m21;
  return {(r1 * m22 - m12 * r2) / det, (m11 * r2 - m21 * r1) / det};
}

CraneParams random_params(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> mass(1.0, 200.0);
  std::uniform_real_distribution<double> length(0.3, 20.0);
  std::uniform_real_distribution<double> friction(0.0, 50.0);
  CraneParams p;
  p.cart_mass_kg = mass(rng);
  p.payload_mass_kg = mass(rng);
  p.rope_length_m = length(rng);
  p.cart_viscous_friction_ns_per_m = friction(rng);
  p.rope_damping_nms_per_rad = friction(rng) * 0.1;
  return p;
}

State random_state(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  return State(5.0 * d(rng), 1.5 * d(rng), 0.3 * d(rng), 0.8 * d(rng));
}

TEST(CraneModel, MatchesEquationOneForRandomStatesAndForces) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> force(-1000.0, 1000.0);
  for (int trial = 0; trial < 2000; ++trial) {
    // The paper's parameters first, then random ones.
    const CraneParams p = trial < 200 ? CraneParams{} : random_params(rng);
    const LinearModel m = continuous_model(p);
    const State x = random_state(rng);
    const double u = force(rng);
    const State xdot = m.A * x + m.B * u;
    const Accelerations acc = solve_equation_1(p, x, u);
    const double scale = 1.0 + std::abs(acc.cart_mps2) + std::abs(acc.theta_rad_s2);
    EXPECT_NEAR(xdot(kCartPos), x(kCartVel), 1e-12) << "trial " << trial;
    EXPECT_NEAR(xdot(kTheta), x(kThetaDot), 1e-12) << "trial " << trial;
    EXPECT_NEAR(xdot(kCartVel), acc.cart_mps2, 1e-12 * scale) << "trial " << trial;
    EXPECT_NEAR(xdot(kThetaDot), acc.theta_rad_s2, 1e-12 * scale) << "trial " << trial;
  }
}

TEST(CraneModel, RopeDampingEntryIsCpOverLMcNotThePrintedCpOverMc) {
  // Only the rope damping acts: th' = 1, everything else zero. Equation (1) gives
  // x'' = Cp / (l mc); the printed (3) would give Cp / mc.
  CraneParams p;
  p.rope_length_m = 2.0;
  const LinearModel m = continuous_model(p);
  const double expected = p.rope_damping_nms_per_rad / (p.rope_length_m * p.cart_mass_kg);
  EXPECT_NEAR(m.A(kCartVel, kThetaDot), expected, 1e-15);
  EXPECT_GT(std::abs(m.A(kCartVel, kThetaDot) - p.rope_damping_nms_per_rad / p.cart_mass_kg), 1e-4);
}

TEST(CraneModel, OutputIsPayloadVelocity) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const CraneParams p = random_params(rng);
    const LinearModel m = continuous_model(p);
    const State x = random_state(rng);
    EXPECT_NEAR(m.C * x, x(kCartVel) + p.rope_length_m * x(kThetaDot), 1e-12);
  }
}

TEST(CraneModel, RejectsImpossibleParameters) {
  const auto with = [](auto edit) {
    CraneParams p;
    edit(p);
    return p;
  };
  EXPECT_THROW(continuous_model(with([](CraneParams& p) { p.cart_mass_kg = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(continuous_model(with([](CraneParams& p) { p.payload_mass_kg = -1.0; })),
               std::invalid_argument);
  EXPECT_THROW(continuous_model(with([](CraneParams& p) { p.rope_length_m = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(
      continuous_model(with([](CraneParams& p) { p.cart_viscous_friction_ns_per_m = -0.1; })),
      std::invalid_argument);
  EXPECT_THROW(continuous_model(with([](CraneParams& p) { p.rope_damping_nms_per_rad = -0.1; })),
               std::invalid_argument);
  EXPECT_THROW(continuous_model(with([](CraneParams& p) { p.gravity_mps2 = 0.0; })),
               std::invalid_argument);
}

// Classical RK4 of x' = A x + B u with u held, n steps over period_s.
State integrate_rk4(const LinearModel& m, State x, double u, double period_s, int steps) {
  const double h = period_s / steps;
  const auto f = [&](const State& s) -> State { return m.A * s + m.B * u; };
  for (int i = 0; i < steps; ++i) {
    const State k1 = f(x);
    const State k2 = f(x + 0.5 * h * k1);
    const State k3 = f(x + 0.5 * h * k2);
    const State k4 = f(x + h * k3);
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

class ZohPeriod : public ::testing::TestWithParam<double> {};

TEST_P(ZohPeriod, MatchesFineRk4WithForceHeld) {
  const double period_s = GetParam();
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> force(-1000.0, 1000.0);
  for (int trial = 0; trial < 50; ++trial) {
    const CraneParams p = trial == 0 ? CraneParams{} : random_params(rng);
    const LinearModel m = continuous_model(p);
    const DiscreteModel d = discretize_zoh(m, period_s);
    EXPECT_DOUBLE_EQ(d.period_s, period_s);
    EXPECT_EQ(d.C, m.C);
    const State x = random_state(rng);
    const double u = force(rng);
    // Step 1 us: RK4's error (h^4 times the 5th derivative) is far below the tolerance.
    const int steps = static_cast<int>(period_s / 1e-6);
    const State expected = integrate_rk4(m, x, u, period_s, steps);
    const State got = d.Ad * x + d.Bd * u;
    const double scale = 1.0 + expected.cwiseAbs().maxCoeff();
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(got(i), expected(i), 1e-9 * scale) << "trial " << trial << " index " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Periods, ZohPeriod, ::testing::Values(0.001, 0.024, 0.1));

TEST(CraneModel, ZohComposesOverPeriods) {
  // Holding u over 2T is the same as two T steps with the same u: Ad2 = Ad^2, Bd2 = (Ad + I) Bd.
  const LinearModel m = continuous_model(CraneParams{});
  const DiscreteModel d1 = discretize_zoh(m, 0.012);
  const DiscreteModel d2 = discretize_zoh(m, 0.024);
  EXPECT_LT((d2.Ad - d1.Ad * d1.Ad).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((d2.Bd - (d1.Ad + Eigen::Matrix4d::Identity()) * d1.Bd).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(CraneModel, ZohRejectsBadPeriods) {
  const LinearModel m = continuous_model(CraneParams{});
  EXPECT_THROW(discretize_zoh(m, 0.0), std::invalid_argument);
  EXPECT_THROW(discretize_zoh(m, -0.001), std::invalid_argument);
  EXPECT_THROW(discretize_zoh(m, std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_THROW(discretize_zoh(m, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::control
