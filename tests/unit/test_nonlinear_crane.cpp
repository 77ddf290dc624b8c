// Tests of the nonlinear plant against invariants (energy, momentum, work), closed forms (pendulum
// periods, Coulomb + viscous coasting) and the independently tested linear model at small angles.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "control/crane_model.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::sim {
namespace {

constexpr double kStep = 1e-3;

PlantParams frictionless() {
  PlantParams p;
  p.crane.cart_viscous_friction_ns_per_m = 0.0;
  p.crane.rope_damping_nms_per_rad = 0.0;
  return p;
}

PlantState moving(double v, double theta, double theta_dot) {
  PlantState s;
  s.cart_vel_mps = v;
  s.theta_rad = theta;
  s.theta_dot_rad_s = theta_dot;
  s.stuck = false;
  return s;
}

// Horizontal momentum of cart + payload; its rate is the sum of the horizontal external forces.
double momentum(const PlantParams& p, const PlantState& s) {
  const double mc = p.crane.cart_mass_kg, mp = p.crane.payload_mass_kg, l = p.crane.rope_length_m;
  return (mc + mp) * s.cart_vel_mps + mp * l * std::cos(s.theta_rad) * s.theta_dot_rad_s;
}

class EnergyAtAngle : public ::testing::TestWithParam<double> {};

TEST_P(EnergyAtAngle, ConservedWithoutFrictionAndMomentumToo) {
  const PlantParams p = frictionless();
  NonlinearCrane crane(p);
  crane.reset(moving(0.7, GetParam(), -0.5));
  const double e0 = crane.energy_j();
  const double p0 = momentum(p, crane.state());
  for (int k = 0; k < 10000; ++k) {
    crane.step(0.0, 0.0, kStep);
    // RK4 at 0.1 ms: local error ~ (omega h)^5 with omega ~ 3 rad/s, far below 1e-9 relative.
    ASSERT_NEAR(crane.energy_j(), e0, 1e-9 * e0) << "t = " << (k + 1) * kStep;
    ASSERT_NEAR(momentum(p, crane.state()), p0, 1e-9 * std::abs(p0) + 1e-12);
  }
}

// 0.05 rad, 1.2 rad and 2.8 rad (almost inverted).
INSTANTIATE_TEST_SUITE_P(Angles, EnergyAtAngle, ::testing::Values(0.05, 1.2, 2.8));

TEST(NonlinearCrane, EnergyGainEqualsWorkOfTheForce) {
  // No friction: E(t) - E(0) = (u + d) (x(t) - x(0)) for constant forces.
  const PlantParams p = frictionless();
  NonlinearCrane crane(p);
  crane.reset(moving(0.0, 0.3, 0.0));
  const double e0 = crane.energy_j();
  for (int k = 0; k < 3000; ++k) {
    crane.step(80.0, -30.0, kStep);
  }
  const double work = 50.0 * crane.state().cart_pos_m;
  ASSERT_GT(std::abs(work), 10.0);
  EXPECT_NEAR(crane.energy_j() - e0, work, 1e-7 * std::abs(work));
}

TEST(NonlinearCrane, EnergyDecreasesWithDampingAtTheDissipatedRate) {
  PlantParams p;  // viscous cart friction 20 Ns/m, rope damping 0.1 Nms/rad
  p.crane.rope_damping_nms_per_rad = 2.0;
  NonlinearCrane crane(p);
  crane.reset(moving(1.0, 0.4, 0.0));
  const double e0 = crane.energy_j();
  // dE/dt = -(Cc x'^2 + Cp th'^2): integrate the dissipation with the trapezoid rule.
  const auto dissipation = [&](const PlantState& s) {
    return p.crane.cart_viscous_friction_ns_per_m * s.cart_vel_mps * s.cart_vel_mps +
           p.crane.rope_damping_nms_per_rad * s.theta_dot_rad_s * s.theta_dot_rad_s;
  };
  double dissipated = 0.0;
  double previous_energy = e0;
  for (int k = 0; k < 5000; ++k) {
    const double before = dissipation(crane.state());
    crane.step(0.0, 0.0, kStep);
    dissipated += 0.5 * kStep * (before + dissipation(crane.state()));
    ASSERT_LE(crane.energy_j(), previous_energy + 1e-12);
    previous_energy = crane.energy_j();
  }
  EXPECT_LT(crane.energy_j(), 0.5 * e0);
  // Trapezoid error over 1 ms steps is ~1e-7 relative for these slow motions.
  EXPECT_NEAR(e0 - crane.energy_j(), dissipated, 1e-5 * e0);
}

TEST(NonlinearCrane, AgreesWithDiscretisedLinearModelAtSmallAngles) {
  PlantParams p;  // Table I, no Coulomb friction (the linear model has none)
  NonlinearCrane crane(p);
  crane.reset(moving(0.0, 0.004, 0.0));
  const control::DiscreteModel d =
      control::discretize_zoh(control::continuous_model(p.crane), kStep);
  control::State x(0.0, 0.0, 0.004, 0.0);
  double max_theta = 0.0, max_theta_dot = 0.0, max_vel = 0.0;
  double err_theta = 0.0, err_theta_dot = 0.0, err_vel = 0.0, err_pos = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double u = 3.0 * std::sin(2.0 * k * kStep) + (k > 2000 ? 2.0 : 0.0);
    crane.step(u, 0.0, kStep);
    x = d.Ad * x + d.Bd * u;
    const PlantState& s = crane.state();
    max_theta = std::max(max_theta, std::abs(s.theta_rad));
    max_theta_dot = std::max(max_theta_dot, std::abs(s.theta_dot_rad_s));
    max_vel = std::max(max_vel, std::abs(s.cart_vel_mps));
    err_pos = std::max(err_pos, std::abs(s.cart_pos_m - x(control::kCartPos)));
    err_vel = std::max(err_vel, std::abs(s.cart_vel_mps - x(control::kCartVel)));
    err_theta = std::max(err_theta, std::abs(s.theta_rad - x(control::kTheta)));
    err_theta_dot = std::max(err_theta_dot, std::abs(s.theta_dot_rad_s - x(control::kThetaDot)));
  }
  ASSERT_GT(max_theta, 0.003);  // the motion is not trivial
  ASSERT_LT(max_theta, 0.03);
  // The neglected terms (sin th - th, cos th - 1, th'^2 sin th) are ~th^2 relative: < 1e-3 here
  // (measured: 1.5e-4 for theta, 1.8e-4 for theta_dot).
  EXPECT_LT(err_theta, 1e-3 * max_theta);
  EXPECT_LT(err_theta_dot, 1e-3 * max_theta_dot);
  EXPECT_LT(err_vel, 1e-3 * max_vel);
  EXPECT_LT(err_pos, 1e-3 * std::max(1e-3, std::abs(crane.state().cart_pos_m)));
}

PlantParams with_coulomb(double static_n, double sliding_n) {
  PlantParams p;
  p.coulomb_static_n = static_n;
  p.coulomb_sliding_n = sliding_n;
  return p;
}

TEST(NonlinearCrane, StaysStuckBelowTheStaticLevel) {
  NonlinearCrane crane(with_coulomb(200.0, 150.0));
  crane.reset(PlantState{});
  for (int k = 0; k < 2000; ++k) {
    crane.step(120.0, 70.0, kStep);  // 190 N in all, below 200 N
    ASSERT_TRUE(crane.state().stuck);
    ASSERT_EQ(crane.state().cart_pos_m, 0.0);
    ASSERT_EQ(crane.state().cart_vel_mps, 0.0);
  }
  crane.step(-190.0, 0.0, kStep);
  EXPECT_TRUE(crane.state().stuck);
}

TEST(NonlinearCrane, BreaksAwayAboveTheStaticLevelAndSlidesAgainstTheSlidingLevel) {
  const PlantParams p = with_coulomb(200.0, 150.0);
  for (const double sign : {1.0, -1.0}) {
    NonlinearCrane crane(p);
    crane.reset(PlantState{});
    crane.step(sign * 210.0, 0.0, kStep);
    EXPECT_FALSE(crane.state().stuck);
    // At theta = 0 the cart starts with x'' = (u - F_sliding) / mc (the payload's inertia only
    // enters through sin^2 theta); after 1 ms theta is ~1e-6 rad.
    const double accel = (210.0 - 150.0) / p.crane.cart_mass_kg;
    EXPECT_NEAR(crane.state().cart_vel_mps, sign * accel * kStep, 1e-3 * accel * kStep);
    for (int k = 0; k < 500; ++k) crane.step(sign * 210.0, 0.0, kStep);
    EXPECT_GT(sign * crane.state().cart_pos_m, 0.1);
  }
}

TEST(NonlinearCrane, PendulumSwingCanBreakTheCartAway) {
  // A large swing pulls on the cart harder than the static level: it must not stay stuck.
  NonlinearCrane crane(with_coulomb(50.0, 40.0));
  PlantState s;
  s.theta_rad = 0.8;
  crane.reset(s);
  bool moved = false;
  for (int k = 0; k < 1000 && !moved; ++k) {
    crane.step(0.0, 0.0, kStep);
    moved = crane.state().cart_pos_m != 0.0;
  }
  EXPECT_TRUE(moved);
}

TEST(NonlinearCrane, CoastingCartDeceleratesAtTheCoulombPlusViscousRateAndStops) {
  // A payload of 1 g: its pull on the cart (~mp g theta < 0.01 N) is negligible next to 150 N, so
  // the cart obeys m v' = -F - Cc v: v(t) = (v0 + F/Cc) exp(-Cc t / m) - F/Cc.
  PlantParams p = with_coulomb(150.0, 150.0);
  p.crane.payload_mass_kg = 1e-3;
  p.crane.cart_viscous_friction_ns_per_m = 10.0;
  const double m = p.crane.cart_mass_kg + p.crane.payload_mass_kg;
  const double f = 150.0, cc = 10.0, v0 = 1.2;
  const double tau = m / cc;
  const double t_stop = tau * std::log((v0 + f / cc) / (f / cc));
  const double x_stop = tau * (v0 + f / cc) * (1.0 - std::exp(-t_stop / tau)) - f / cc * t_stop;

  NonlinearCrane crane(p);
  crane.reset(moving(v0, 0.0, 0.0));
  double t = 0.0;
  double stopped_at = -1.0;
  while (t < 3.0) {
    crane.step(0.0, 0.0, kStep);
    t += kStep;
    const PlantState& s = crane.state();
    if (stopped_at < 0.0 && t < t_stop - kStep) {
      const double expected = (v0 + f / cc) * std::exp(-t / tau) - f / cc;
      ASSERT_NEAR(s.cart_vel_mps, expected, 1e-4) << "t = " << t;
    }
    if (stopped_at < 0.0 && s.cart_vel_mps == 0.0) stopped_at = t;
    if (stopped_at >= 0.0) {
      ASSERT_EQ(s.cart_vel_mps, 0.0) << "the cart started again at t = " << t;
      ASSERT_TRUE(s.stuck);
    }
  }
  ASSERT_GT(stopped_at, 0.0);
  EXPECT_NEAR(stopped_at, t_stop, kStep);  // stops within the 1 ms step that holds the zero
  EXPECT_NEAR(crane.state().cart_pos_m, x_stop, 1e-5);
}

TEST(NonlinearCrane, SlidingFrictionRemovesMomentumAtItsLevelWithARealPayload) {
  // 10 kg payload, no viscous friction: the horizontal momentum falls by exactly F_sliding per
  // second while the cart slides forward, whatever the pendulum does; then the cart stays put
  // because the swing (~mp g theta < 150 N) cannot break it away.
  PlantParams p = with_coulomb(150.0, 150.0);
  p.crane.cart_viscous_friction_ns_per_m = 0.0;
  NonlinearCrane crane(p);
  crane.reset(moving(1.0, 0.0, 0.0));
  const double p0 = momentum(p, crane.state());
  double t = 0.0;
  while (crane.state().cart_vel_mps > 0.0) {
    ASSERT_NEAR(momentum(p, crane.state()), p0 - 150.0 * t, 1e-8 * p0) << "t = " << t;
    crane.step(0.0, 0.0, kStep);
    t += kStep;
    ASSERT_LT(t, 2.0);
  }
  EXPECT_TRUE(crane.state().stuck);
  const double x_stop = crane.state().cart_pos_m;
  double max_theta = 0.0;
  for (int k = 0; k < 5000; ++k) {
    crane.step(0.0, 0.0, kStep);
    ASSERT_EQ(crane.state().cart_pos_m, x_stop);
    max_theta = std::max(max_theta, std::abs(crane.state().theta_rad));
  }
  EXPECT_GT(max_theta, 0.01);  // the payload still swings above the stuck cart
}

// Period of a pendulum of amplitude theta0 on a fixed pivot: 2 pi sqrt(l/g) / AGM(1,
// cos(theta0/2)).
double exact_period(double l, double g, double theta0) {
  double a = 1.0, b = std::cos(theta0 / 2.0);
  for (int i = 0; i < 10; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return 2.0 * std::numbers::pi * std::sqrt(l / g) / a;
}

double measured_period(double theta0) {
  PlantParams p = with_coulomb(1e7, 1e7);  // the cart cannot move
  p.crane.rope_damping_nms_per_rad = 0.0;
  NonlinearCrane crane(p);
  PlantState s;
  s.theta_rad = theta0;
  crane.reset(s);
  // Downward zero crossings, linearly interpolated between 1 ms samples (theta is nearly linear
  // in time at its zeros, where theta'' = 0).
  std::vector<double> crossings;
  double t = 0.0, previous = theta0;
  while (crossings.size() < 11) {
    crane.step(0.0, 0.0, kStep);
    t += kStep;
    const double now = crane.state().theta_rad;
    if (previous > 0.0 && now <= 0.0) crossings.push_back(t - kStep * now / (now - previous));
    previous = now;
  }
  EXPECT_EQ(crane.state().cart_pos_m, 0.0);
  return (crossings.back() - crossings.front()) / 10.0;
}

TEST(NonlinearCrane, SmallAnglePeriodIsTwoPiSqrtLOverG) {
  const PlantParams p;
  const double small =
      2.0 * std::numbers::pi * std::sqrt(p.crane.rope_length_m / p.crane.gravity_mps2);
  // The amplitude correction at 0.01 rad is theta0^2 / 16 = 6e-6 relative.
  EXPECT_NEAR(measured_period(0.01), small, 2e-5 * small);
}

TEST(NonlinearCrane, LargeAnglePeriodMatchesTheEllipticIntegral) {
  const PlantParams p;
  const double expected = exact_period(p.crane.rope_length_m, p.crane.gravity_mps2, 1.5);
  const double small =
      2.0 * std::numbers::pi * std::sqrt(p.crane.rope_length_m / p.crane.gravity_mps2);
  ASSERT_GT(expected, 1.1 * small);  // the correction is large: the test can tell the difference
  EXPECT_NEAR(measured_period(1.5), expected, 1e-5 * expected);
}

TEST(NonlinearCrane, SplitsTheStepIntoEqualSubsteps) {
  // One 1 ms step with max 0.1 ms sub-steps is the same computation as ten 0.1 ms steps.
  PlantParams p = with_coulomb(150.0, 120.0);
  NonlinearCrane one(p), ten(p);
  one.reset(moving(0.3, 0.2, 0.1));
  ten.reset(moving(0.3, 0.2, 0.1));
  for (int k = 0; k < 300; ++k) {
    const double u = 300.0 * std::sin(k * 0.02);
    one.step(u, 0.0, 1e-3);
    for (int i = 0; i < 10; ++i) ten.step(u, 0.0, 1e-4);
  }
  EXPECT_NEAR(one.state().cart_pos_m, ten.state().cart_pos_m, 1e-12);
  EXPECT_NEAR(one.state().theta_rad, ten.state().theta_rad, 1e-12);
  EXPECT_EQ(one.state().stuck, ten.state().stuck);
}

TEST(NonlinearCrane, PayloadVelocityIsHorizontalVelocityOfTheMass) {
  PlantParams p;
  NonlinearCrane crane(p);
  crane.reset(moving(0.4, 0.5, 0.3));
  EXPECT_NEAR(crane.payload_velocity_mps(), 0.4 + p.crane.rope_length_m * std::cos(0.5) * 0.3,
              1e-15);
}

TEST(NonlinearCrane, RejectsBadParametersAndSteps) {
  const auto bad = [](auto edit) {
    PlantParams p;
    edit(p);
    return p;
  };
  EXPECT_THROW(NonlinearCrane(bad([](PlantParams& p) { p.crane.cart_mass_kg = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(NonlinearCrane(bad([](PlantParams& p) { p.crane.rope_length_m = -1.0; })),
               std::invalid_argument);
  EXPECT_THROW(NonlinearCrane(bad([](PlantParams& p) { p.coulomb_sliding_n = -1.0; })),
               std::invalid_argument);
  EXPECT_THROW(NonlinearCrane(bad([](PlantParams& p) {
                 p.coulomb_static_n = 100.0;
                 p.coulomb_sliding_n = 150.0;
               })),
               std::invalid_argument);
  EXPECT_THROW(NonlinearCrane(bad([](PlantParams& p) { p.max_substep_s = 0.0; })),
               std::invalid_argument);
  NonlinearCrane crane{PlantParams{}};
  EXPECT_THROW(crane.step(0.0, 0.0, -1e-3), std::invalid_argument);
  EXPECT_THROW(crane.step(std::nan(""), 0.0, 1e-3), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::sim
