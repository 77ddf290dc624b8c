// Tests of the variable-rope plant against physics it must obey, not against its own formulas:
// the energy balance with the hoist doing work, the conserved horizontal momentum, the pendulum
// frequency at each length, the adiabatic growth of the swing angle during a lift, a fine-step
// reference integration of the Newton (not Lagrange) form of the same mechanics, and today's
// fixed-rope plant when the brake holds.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/sim/hoist_drive.hpp"
#include "tools/sim/hoisting_crane.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::sim {
namespace {

HoistingPlantParams lossless() {
  HoistingPlantParams p;
  p.crane.cart_viscous_friction_ns_per_m = 0.0;
  p.crane.rope_damping_nms_per_rad = 0.0;
  return p;
}

HoistingPlantParams lossy() {
  HoistingPlantParams p;  // Table I's Cc = 20 Ns/m, with more rope damping and a drum
  p.crane.rope_damping_nms_per_rad = 1.5;
  p.drum_mass_kg = 4.0;
  p.hoist_friction_ns_per_m = 30.0;
  return p;
}

HoistDriveParams drive_for(const HoistingPlantParams& p) {
  HoistDriveParams d;
  d.tuned_mass_kg = p.crane.payload_mass_kg + p.drum_mass_kg;
  return d;
}

HoistingState hanging(double length_m, double theta_rad) {
  HoistingState s;
  s.rope_length_m = length_m;
  s.theta_rad = theta_rad;
  return s;
}

// Horizontal momentum of cart and payload (the drum moves with the cart and adds none).
double horizontal_momentum(const HoistingPlantParams& p, const HoistingState& s) {
  const double mc = p.crane.cart_mass_kg, mp = p.crane.payload_mass_kg;
  const double payload_vx = s.cart_vel_mps + s.rope_speed_mps * std::sin(s.theta_rad) +
                            s.rope_length_m * s.theta_dot_rad_s * std::cos(s.theta_rad);
  return mc * s.cart_vel_mps + mp * payload_vx;
}

// Mechanical energy from the payload's Cartesian velocity and height (not from the plant's
// expression in generalised coordinates).
double cartesian_energy(const HoistingPlantParams& p, const HoistingState& s) {
  const double mc = p.crane.cart_mass_kg, mp = p.crane.payload_mass_kg;
  const double st = std::sin(s.theta_rad), ct = std::cos(s.theta_rad);
  const double l = s.rope_length_m, r = s.rope_speed_mps, w = s.theta_dot_rad_s;
  const double vx = s.cart_vel_mps + r * st + l * w * ct;
  const double vy = -r * ct + l * w * st;
  const double height = -l * ct;
  return 0.5 * mc * s.cart_vel_mps * s.cart_vel_mps + 0.5 * mp * (vx * vx + vy * vy) +
         0.5 * p.drum_mass_kg * r * r + mp * p.crane.gravity_mps2 * height;
}

TEST(HoistingCrane, EnergyChangeIsTheWorkOfCartAndHoistLessTheDissipatedEnergy) {
  // A lift from 4 m to 1.8 m at 0.4 m/s with a 0.3 rad swing while the cart is pushed to and fro.
  const HoistingPlantParams p = lossy();
  HoistingCrane crane(p);
  HoistingState s0 = hanging(4.0, 0.3);
  s0.theta_dot_rad_s = -0.2;
  crane.reset(s0);
  HoistDrive drive(drive_for(p));
  drive.enable(crane.holding_force_n(0.0));
  crane.open_brake();
  constexpr double h = 1e-4;
  const auto dissipation = [&](const HoistingState& s) {
    return p.crane.cart_viscous_friction_ns_per_m * s.cart_vel_mps * s.cart_vel_mps +
           p.crane.rope_damping_nms_per_rad * s.theta_dot_rad_s * s.theta_dot_rad_s +
           p.hoist_friction_ns_per_m * s.rope_speed_mps * s.rope_speed_mps;
  };
  const double e0 = cartesian_energy(p, crane.state());
  double cart_work = 0.0, hoist_work = 0.0, dissipated = 0.0;
  for (int k = 0; k < 60000; ++k) {
    const HoistingState before = crane.state();
    const double u = 40.0 * std::sin(1.3 * k * h);
    const double f = drive.update(-0.4, before.rope_speed_mps, h);
    crane.step(u, 0.0, f, h);
    const HoistingState& after = crane.state();
    // Inputs are constant over the step, so their work is exact: force times displacement.
    cart_work += u * (after.cart_pos_m - before.cart_pos_m);
    hoist_work += -f * (after.rope_length_m - before.rope_length_m);
    dissipated += 0.5 * h * (dissipation(before) + dissipation(after));
  }
  const HoistingState& end = crane.state();
  // The lift happened: 6 s at 0.4 m/s less the 0.8 s ramp's 0.16 m and the loop's lag.
  ASSERT_LT(end.rope_length_m, 2.0);
  ASSERT_GT(hoist_work, p.crane.payload_mass_kg * p.crane.gravity_mps2 * 2.0);
  ASSERT_GT(std::abs(cart_work), 1.0);
  ASSERT_GT(dissipated, 10.0);
  const double balance = cart_work + hoist_work - dissipated;
  // Trapezoid rule over 0.1 ms steps: ~(w h)^2 / 12 relative, below 1e-7 (measured: 6.6e-8 J of
  // 252 J hoist work and 49 J dissipated).
  EXPECT_NEAR(cartesian_energy(p, end) - e0, balance, 1e-7 * (hoist_work + dissipated));
  // The plant's own energy is the same quantity.
  EXPECT_NEAR(crane.energy_j(), cartesian_energy(p, end), 1e-9 * hoist_work);
}

TEST(HoistingCrane, HorizontalMomentumIsConservedWhileHoistingWithoutHorizontalForces) {
  // The hoist force is internal (drum on the cart pulling the payload): it cannot push the
  // system sideways, whatever the swing and the rope speed do.
  const HoistingPlantParams p = lossless();
  HoistingCrane crane(p);
  HoistingState s0 = hanging(2.0, 0.5);
  s0.cart_vel_mps = 0.3;
  crane.reset(s0);
  crane.open_brake();
  const double p0 = horizontal_momentum(p, crane.state());
  for (int k = 0; k < 4000; ++k) {
    // A hoist force that lowers, then lifts: l' is far from constant.
    const double f = k < 2000 ? 80.0 : 120.0;
    crane.step(0.0, 0.0, f, 1e-3);
    ASSERT_NEAR(horizontal_momentum(p, crane.state()), p0, 1e-9 * std::abs(p0));
    // The payload's horizontal velocity includes the rope's own speed along the tilted rope.
    const HoistingState& x = crane.state();
    ASSERT_NEAR(crane.payload_velocity_mps(),
                (p0 - p.crane.cart_mass_kg * x.cart_vel_mps) / p.crane.payload_mass_kg, 1e-9);
  }
  EXPECT_GT(std::abs(crane.state().rope_length_m - 2.0), 0.1);
}

TEST(HoistingCrane, BrakeStopsTheRopeWithoutChangingTheMomentaItDoesNotActOn) {
  // A rigid brake acts on l only: the horizontal momentum dT/dx' and the angular momentum
  // dT/dth' are unchanged by its impulse, l' = 0 after it, and it takes energy, never gives.
  const HoistingPlantParams p = lossy();
  HoistingCrane crane(p);
  HoistingState s = hanging(3.0, 0.4);
  s.theta_dot_rad_s = 0.7;
  s.cart_vel_mps = 0.5;
  s.rope_speed_mps = -0.45;
  s.brake_closed = false;
  crane.reset(s);
  const auto angular = [&](const HoistingState& x) {
    const double mp = p.crane.payload_mass_kg;
    return mp * x.rope_length_m *
           (x.rope_length_m * x.theta_dot_rad_s + x.cart_vel_mps * std::cos(x.theta_rad));
  };
  const double px0 = horizontal_momentum(p, crane.state());
  const double pth0 = angular(crane.state());
  const double e0 = crane.energy_j();
  crane.close_brake();
  EXPECT_TRUE(crane.state().brake_closed);
  EXPECT_EQ(crane.state().rope_speed_mps, 0.0);
  EXPECT_NEAR(horizontal_momentum(p, crane.state()), px0, 1e-12 * std::abs(px0));
  EXPECT_NEAR(angular(crane.state()), pth0, 1e-12 * std::abs(pth0));
  EXPECT_NE(crane.state().cart_vel_mps, 0.5);  // the impulse did reach the cart
  EXPECT_GT(crane.brake_dissipated_j(), 0.0);
  EXPECT_NEAR(e0 - crane.energy_j(), crane.brake_dissipated_j(), 1e-12 * std::abs(e0));
  // Then the brake holds the length, whatever the hoist force says.
  for (int k = 0; k < 1000; ++k) crane.step(50.0, 0.0, 1e4, 1e-3);
  EXPECT_EQ(crane.state().rope_length_m, 3.0);
}

// Frequency from downward zero crossings of theta over ten periods.
double measured_frequency(HoistingCrane& crane, double dt) {
  std::vector<double> crossings;
  double t = 0.0, previous = crane.state().theta_rad;
  while (crossings.size() < 11) {
    crane.step(0.0, 0.0, 0.0, dt);
    t += dt;
    const double now = crane.state().theta_rad;
    if (previous > 0.0 && now <= 0.0) crossings.push_back(t - dt * now / (now - previous));
    previous = now;
  }
  return 2.0 * std::numbers::pi * 10.0 / (crossings.back() - crossings.front());
}

class FrequencyAtLength : public ::testing::TestWithParam<double> {};

TEST_P(FrequencyAtLength, IsSqrtGOverLWithTheCartMassCorrection) {
  // Brake closed, free frictionless cart: w^2 = g (mc + mp) / (mc l) (the cart recoils against
  // the swing); with a cart too heavy to move it is the pendulum's g / l.
  const double l = GetParam();
  for (const double cart_mass : {38.0, 1e9}) {
    HoistingPlantParams p = lossless();
    p.crane.cart_mass_kg = cart_mass;
    HoistingCrane crane(p);
    crane.reset(hanging(l, 0.01));
    const double g = p.crane.gravity_mps2, mp = p.crane.payload_mass_kg;
    const double expected = std::sqrt(g * (cart_mass + mp) / (cart_mass * l));
    // Amplitude correction theta0^2 / 16 = 6e-6; crossing interpolation at 1 ms below that.
    // Measured: -6.3e-6 with the cart held, -1.3e-5 with it free, at every length.
    EXPECT_NEAR(measured_frequency(crane, 1e-3), expected, 2e-5 * expected)
        << "l = " << l << " m, mc = " << cart_mass << " kg";
  }
}

TEST_P(FrequencyAtLength, IsSqrtGOverLWithTheCartHeldByStaticFriction) {
  const double l = GetParam();
  HoistingPlantParams p = lossless();
  p.coulomb_static_n = 1e7;
  p.coulomb_sliding_n = 1e7;
  HoistingCrane crane(p);
  crane.reset(hanging(l, 0.01));
  const double expected = std::sqrt(p.crane.gravity_mps2 / l);
  EXPECT_NEAR(measured_frequency(crane, 1e-3), expected, 2e-5 * expected);
  EXPECT_EQ(crane.state().cart_pos_m, 0.0);
  EXPECT_TRUE(crane.state().stuck);
}

TEST_P(FrequencyAtLength, IsUnchangedWhenTheDriveHoldsTheRopeInsteadOfTheBrake) {
  // The drive's speed loop holds the rope like a stiff spring and damper (Ki = 560 N/m, Kp =
  // 280 Ns/m); the swing pulls on it only at second order in theta (the tension's 2 w ripple,
  // mp g th0^2 ~ 0.01 N), so the frequency is the brake's to 1e-4 (measured: -2.3e-5 at 0.5 m,
  // -7.9e-6 at 10 m; the rope sags by 2e-5 m).
  const double l = GetParam();
  HoistingPlantParams p = lossless();
  p.crane.cart_mass_kg = 1e9;
  HoistingCrane crane(p);
  crane.reset(hanging(l, 0.01));
  HoistDrive drive(drive_for(p));
  drive.enable(crane.holding_force_n(0.0));
  crane.open_brake();
  std::vector<double> crossings;
  double t = 0.0, previous = crane.state().theta_rad;
  constexpr double dt = 1e-4;
  while (crossings.size() < 11) {
    crane.step(0.0, 0.0, drive.update(0.0, crane.state().rope_speed_mps, dt), dt);
    t += dt;
    const double now = crane.state().theta_rad;
    if (previous > 0.0 && now <= 0.0) crossings.push_back(t - dt * now / (now - previous));
    previous = now;
  }
  const double expected = std::sqrt(p.crane.gravity_mps2 / l);
  EXPECT_NEAR(2.0 * std::numbers::pi * 10.0 / (crossings.back() - crossings.front()), expected,
              1e-4 * expected);
  EXPECT_NEAR(crane.state().rope_length_m, l, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Lengths, FrequencyAtLength, ::testing::Values(0.5, 1.0, 2.5, 5.0, 10.0));

TEST(HoistingCrane, SwingAngleGrowsAsLengthToTheMinusThreeQuartersInASlowLift) {
  // The adiabatic invariant of a slowly shortened pendulum is E_swing / w with
  // E_swing = 1/2 mp g l th0^2 and w = sqrt(g / l): th0 ~ l^(-3/4). Without the Coriolis term
  // the angle would not grow at all. Held cart, no damping, lift 4 m -> 1 m at 2 cm/s.
  HoistingPlantParams p = lossless();
  p.crane.cart_mass_kg = 1e9;
  HoistingCrane crane(p);
  crane.reset(hanging(4.0, 0.02));
  HoistDrive drive(drive_for(p));
  drive.enable(crane.holding_force_n(0.0));
  crane.open_brake();
  constexpr double dt = 1e-3;
  const auto amplitude = [](const HoistingState& s, double l_now, double g) {
    // From the swing energy at that length: th0^2 = th^2 + th'^2 l / g.
    return std::sqrt(s.theta_rad * s.theta_rad + s.theta_dot_rad_s * s.theta_dot_rad_s * l_now / g);
  };
  const double g = p.crane.gravity_mps2;
  const double a0 = amplitude(crane.state(), 4.0, g);
  while (crane.state().rope_length_m > 1.0) {
    crane.step(0.0, 0.0, drive.update(-0.02, crane.state().rope_speed_mps, dt), dt);
  }
  const double l_end = crane.state().rope_length_m;
  const double expected = a0 * std::pow(l_end / 4.0, -0.75);
  ASSERT_GT(expected, 2.5 * a0);
  // The invariant holds to first order in l' / (l w) = 0.006 at the end (measured: 1% low).
  EXPECT_NEAR(amplitude(crane.state(), l_end, g), expected, 0.02 * expected);
}

// The same mechanics in Newton's form, written from free bodies: the payload (rope tension Tr
// along the rope, the rope damping as a force Cp th' / l across it, gravity), the cart (drive
// force, friction, the rope's pull at the pivot and the damping's reaction) and the drum
// (m_h l'' = Tr - F_h - Ch l'). Unknowns (x'', th'', l'', Tr), solved as a 4x4 linear system.
struct Newton {
  HoistingPlantParams p;
  bool coriolis = true;  // false drops the 2 l' th' term: a wrong model the test must reject

  Eigen::Matrix<double, 6, 1> derivative(const Eigen::Matrix<double, 6, 1>& y, double u,
                                         double f) const {
    const double mc = p.crane.cart_mass_kg, mp = p.crane.payload_mass_kg, mh = p.drum_mass_kg;
    const double g = p.crane.gravity_mps2, cc = p.crane.cart_viscous_friction_ns_per_m;
    const double cp = p.crane.rope_damping_nms_per_rad, ch = p.hoist_friction_ns_per_m;
    const double v = y(1), th = y(2), w = y(3), l = y(4), r = y(5);
    const double st = std::sin(th), ct = std::cos(th);
    const double cor = coriolis ? 2.0 * r * w : 0.0;
    Eigen::Matrix4d a;
    Eigen::Vector4d b;
    // Payload along the rope (outward unit vector (sin, -cos)): mp (x'' st + l'' - l w^2) =
    // -Tr + mp g ct.
    a.row(0) << mp * st, 0.0, mp, 1.0;
    b(0) = mp * l * w * w + mp * g * ct;
    // Payload across the rope ((cos, sin)): mp (x'' ct + 2 l' w + l th'') = -mp g st - cp w / l.
    a.row(1) << mp * ct, mp * l, 0.0, 0.0;
    b(1) = -mp * cor - mp * g * st - cp * w / l;
    // Cart: mc x'' = u - cc v + Tr st + (cp w / l) ct.
    a.row(2) << mc, 0.0, 0.0, -st;
    b(2) = u - cc * v + cp * w / l * ct;
    // Drum: mh l'' - Tr = -F_h - ch l'.
    a.row(3) << 0.0, 0.0, mh, -1.0;
    b(3) = -f - ch * r;
    const Eigen::Vector4d z = a.partialPivLu().solve(b);
    Eigen::Matrix<double, 6, 1> d;
    d << v, z(0), w, z(1), r, z(2);
    return d;
  }

  void rk4(Eigen::Matrix<double, 6, 1>& y, double u, double f, double h) const {
    const auto k1 = derivative(y, u, f);
    const auto k2 = derivative(y + 0.5 * h * k1, u, f);
    const auto k3 = derivative(y + 0.5 * h * k2, u, f);
    const auto k4 = derivative(y + h * k3, u, f);
    y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
};

Eigen::Matrix<double, 6, 1> vector_of(const HoistingState& s) {
  Eigen::Matrix<double, 6, 1> y;
  y << s.cart_pos_m, s.cart_vel_mps, s.theta_rad, s.theta_dot_rad_s, s.rope_length_m,
      s.rope_speed_mps;
  return y;
}

TEST(HoistingCrane, LiftAtConstantSpeedMatchesAFineStepNewtonIntegration) {
  // 4 s lifting at 0.4 m/s from 3 m while travelling and swinging; the plant at 1 ms steps
  // (0.1 ms sub-steps), the reference by RK4 at 5 us on the same piecewise-constant inputs: its
  // own truncation error is (5/100)^4 = 6e-6 of the plant's. (1 us gives the same result here
  // and costs 95 s in the sanitizer builds of CI; 5 us costs a fifth.)
  const HoistingPlantParams p = lossy();
  HoistingCrane crane(p);
  HoistingState s0 = hanging(3.0, 0.15);
  crane.reset(s0);
  // A stiff drive (50 rad/s, integral corner 10 rad/s) keeps the speed constant against the
  // drum's friction and the swing's tension ripple.
  HoistDriveParams dp = drive_for(p);
  dp.speed_bandwidth_rad_s = 50.0;
  dp.integral_corner_rad_s = 10.0;
  HoistDrive drive(dp);
  drive.enable(crane.holding_force_n(0.0));
  crane.open_brake();
  const Newton reference{p, true};
  const Newton no_coriolis{p, false};
  Eigen::Matrix<double, 6, 1> y = vector_of(crane.state());
  Eigen::Matrix<double, 6, 1> y_wrong = y;
  constexpr double dt = 1e-3;
  constexpr int kFine = 200;
  double max_error = 0.0, max_wrong = 0.0, min_speed = 0.0, max_speed = -1.0;
  for (int k = 0; k < 4000; ++k) {
    const double u = k < 1500 ? 30.0 : -30.0;
    const double f = drive.update(-0.4, crane.state().rope_speed_mps, dt);
    crane.step(u, 0.0, f, dt);
    for (int i = 0; i < kFine; ++i) reference.rk4(y, u, f, dt / kFine);
    // The wrong model needs no fine step: it differs by far more than its own error at 10 us.
    for (int i = 0; i < 100; ++i) no_coriolis.rk4(y_wrong, u, f, dt / 100);
    const Eigen::Matrix<double, 6, 1> x = vector_of(crane.state());
    max_error = std::max(max_error, (x - y).cwiseAbs().maxCoeff());
    max_wrong = std::max(max_wrong, (x - y_wrong).cwiseAbs().maxCoeff());
    if (k >= 1500) {  // after the ramp (0.8 s at 0.5 m/s^2) and the loop's settling
      min_speed = std::min(min_speed, crane.state().rope_speed_mps);
      max_speed = std::max(max_speed, crane.state().rope_speed_mps);
    }
  }
  // It was a lift at constant speed, with a real swing.
  // (The cart's reversal at 1.5 s shakes the tension: measured within 0.011 m/s.)
  EXPECT_NEAR(min_speed, -0.4, 0.02);
  EXPECT_NEAR(max_speed, -0.4, 0.02);
  EXPECT_NEAR(crane.state().rope_length_m, 3.0 - (1.6 - 0.16), 0.05);
  // RK4 at 0.1 ms against 5 us: the difference is the plant's truncation error (measured
  // 1.0e-13 in any coordinate; 1.7e-13 against 1 us, the reference's rounding over 4 million
  // steps).
  EXPECT_LT(max_error, 1e-9);
  // The Coriolis term is visible at that resolution by many orders of magnitude.
  EXPECT_GT(max_wrong, 1e-3);
}

// The small-angle model the MPC will rebuild every period (see /work/notes/hoist-readme.md):
// rows 1 and 2 linearised in th with l, l', l'' as known functions of time,
//   mc x''  = u - Cc x' + (Cp / l) th' + mp (g - l'') th
//   l th''  = -x'' - g th - (2 l' + Cp / (mp l)) th'
// i.e. today's A(l) plus A(2,3) -= mp l'' / mc, A(4,3) += mp l'' / (mc l), A(4,4) -= 2 l' / l.
struct SmallAngleModel {
  HoistingPlantParams p;
  bool with_rope_rate = true;  // false: today's A(l) frozen at each instant's length

  Eigen::Vector4d derivative(const Eigen::Vector4d& z, double u, double l, double r,
                             double a) const {
    const double mc = p.crane.cart_mass_kg, mp = p.crane.payload_mass_kg, g = p.crane.gravity_mps2;
    const double cc = p.crane.cart_viscous_friction_ns_per_m, cp = p.crane.rope_damping_nms_per_rad;
    const double rate = with_rope_rate ? r : 0.0, accel = with_rope_rate ? a : 0.0;
    const double xdd = (u - cc * z(1) + cp / l * z(3) + mp * (g - accel) * z(2)) / mc;
    const double thdd = (-xdd - g * z(2) - (2.0 * rate + cp / (mp * l)) * z(3)) / l;
    return {z(1), xdd, z(3), thdd};
  }
};

TEST(HoistingCrane, SmallAngleLiftFollowsTheLinearTimeVaryingModel) {
  // A lift from 3 m at 0.4 m/s while the cart starts and stops, angles below 0.02 rad: the
  // linear model with the rope's rate agrees to the neglected th^2; frozen at each length
  // without the 2 l' / l term it does not.
  const HoistingPlantParams p = lossy();
  HoistingCrane crane(p);
  crane.reset(hanging(3.0, 0.0));
  HoistDrive drive(drive_for(p));
  drive.enable(crane.holding_force_n(0.0));
  crane.open_brake();
  const SmallAngleModel ltv{p, true}, frozen{p, false};
  Eigen::Vector4d z = Eigen::Vector4d::Zero(), z_frozen = z;
  constexpr double h = 1e-4;
  double max_theta = 0.0, err = 0.0, err_frozen = 0.0;
  for (int k = 0; k < 50000; ++k) {
    const double t = k * h;
    const double u = t < 1.0 ? 2.0 : (t < 2.0 ? -2.0 : 0.0);
    const HoistingState before = crane.state();
    crane.step(u, 0.0, drive.update(-0.4, before.rope_speed_mps, h), h);
    const HoistingState& after = crane.state();
    // The rope's motion over the step, taken from the plant: mid-step length and rate.
    const double l = 0.5 * (before.rope_length_m + after.rope_length_m);
    const double r = 0.5 * (before.rope_speed_mps + after.rope_speed_mps);
    const double a = (after.rope_speed_mps - before.rope_speed_mps) / h;
    for (auto* pair : {&z, &z_frozen}) {
      const SmallAngleModel& m = pair == &z ? ltv : frozen;
      const Eigen::Vector4d k1 = m.derivative(*pair, u, l, r, a);
      const Eigen::Vector4d k2 = m.derivative(*pair + 0.5 * h * k1, u, l, r, a);
      const Eigen::Vector4d k3 = m.derivative(*pair + 0.5 * h * k2, u, l, r, a);
      const Eigen::Vector4d k4 = m.derivative(*pair + h * k3, u, l, r, a);
      *pair += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    max_theta = std::max(max_theta, std::abs(after.theta_rad));
    err = std::max(err, std::abs(after.theta_rad - z(2)));
    err_frozen = std::max(err_frozen, std::abs(after.theta_rad - z_frozen(2)));
  }
  ASSERT_GT(max_theta, 0.005);
  ASSERT_LT(max_theta, 0.03);
  ASSERT_LT(crane.state().rope_length_m, 1.3);
  // Measured: 2.2e-4 of the largest angle (th^2 = 2.7e-4), and 0.53 for the frozen model.
  EXPECT_LT(err, 1e-3 * max_theta);
  EXPECT_GT(err_frozen, 0.1 * max_theta);
}

TEST(HoistingCrane, WithTheBrakeClosedItIsTodaysFixedRopePlant) {
  // Measured bit-identical on x86-64 with GCC; the tolerances leave room for a compiler that
  // contracts the two plants' differently ordered sums into different fused operations.
  HoistingPlantParams hp;  // Table I without Coulomb friction (the fixed-rope plant's own)
  hp.crane.rope_length_m = 2.2;
  PlantParams fp;
  fp.crane = hp.crane;
  HoistingCrane hoisting(hp);
  NonlinearCrane fixed(fp);
  HoistingState hs = hanging(2.2, 0.6);
  hs.cart_vel_mps = -0.4;
  hs.theta_dot_rad_s = 0.3;
  hoisting.reset(hs);
  PlantState fs;
  fs.cart_vel_mps = -0.4;
  fs.theta_rad = 0.6;
  fs.theta_dot_rad_s = 0.3;
  fs.stuck = false;
  fixed.reset(fs);
  const double mgl = hp.crane.payload_mass_kg * hp.crane.gravity_mps2 * 2.2;
  for (int k = 0; k < 5000; ++k) {
    const double u = 250.0 * std::sin(0.004 * k) + (k > 3000 ? 90.0 : 0.0);
    hoisting.step(u, 10.0, 0.0, 1e-3);
    fixed.step(u, 10.0, 1e-3);
    const HoistingState& a = hoisting.state();
    const PlantState& b = fixed.state();
    ASSERT_NEAR(a.cart_pos_m, b.cart_pos_m, 1e-11) << k;
    ASSERT_NEAR(a.cart_vel_mps, b.cart_vel_mps, 1e-11) << k;
    ASSERT_NEAR(a.theta_rad, b.theta_rad, 1e-11) << k;
    ASSERT_NEAR(a.theta_dot_rad_s, b.theta_dot_rad_s, 1e-11) << k;
    ASSERT_EQ(a.rope_length_m, 2.2);
    // Energies differ by the potential's zero: the pivot's height here, the rest position there.
    ASSERT_NEAR(hoisting.energy_j() + mgl, fixed.energy_j(), 1e-9 * mgl);
    ASSERT_NEAR(hoisting.payload_velocity_mps(), fixed.payload_velocity_mps(), 1e-11);
  }
}

TEST(HoistingCrane, WithTheBrakeClosedItSticksAndSlipsAsTodaysPlant) {
  // Coulomb friction 150 N static, 120 N sliding: the force crosses the break-away level, the
  // cart slides, stops, sticks and breaks away the other way; the two plants take the same path.
  HoistingPlantParams hp;
  hp.coulomb_static_n = 150.0;
  hp.coulomb_sliding_n = 120.0;
  PlantParams fp;
  fp.crane = hp.crane;
  fp.coulomb_static_n = 150.0;
  fp.coulomb_sliding_n = 120.0;
  HoistingCrane hoisting(hp);
  NonlinearCrane fixed(fp);
  hoisting.reset(hanging(hp.crane.rope_length_m, 0.1));
  PlantState fs;
  fs.theta_rad = 0.1;
  fixed.reset(fs);
  int transitions = 0;
  bool was_stuck = true;
  for (int k = 0; k < 8000; ++k) {
    const double u = 220.0 * std::sin(0.0015 * k);
    hoisting.step(u, 0.0, 0.0, 1e-3);
    fixed.step(u, 0.0, 1e-3);
    const HoistingState& a = hoisting.state();
    const PlantState& b = fixed.state();
    ASSERT_EQ(a.stuck, b.stuck) << k;
    ASSERT_NEAR(a.cart_pos_m, b.cart_pos_m, 1e-10) << k;
    ASSERT_NEAR(a.cart_vel_mps, b.cart_vel_mps, 1e-10) << k;
    ASSERT_NEAR(a.theta_rad, b.theta_rad, 1e-10) << k;
    ASSERT_NEAR(a.theta_dot_rad_s, b.theta_dot_rad_s, 1e-10) << k;
    if (a.stuck != was_stuck) ++transitions;
    was_stuck = a.stuck;
  }
  EXPECT_GE(transitions, 4);  // stuck and sliding, both ways
}

TEST(HoistingCrane, ACartHeldByFrictionStaysPutWhileTheLoadIsLifted) {
  // 150 N of static friction holds the cart against a 0.1 rad swing's pull (~ mp g th = 10 N)
  // while the load goes up 2 m: x stays exactly 0.
  HoistingPlantParams p;
  p.coulomb_static_n = 150.0;
  p.coulomb_sliding_n = 120.0;
  p.drum_mass_kg = 4.0;
  HoistingCrane crane(p);
  crane.reset(hanging(3.0, 0.1));
  HoistDrive drive(drive_for(p));
  drive.enable(crane.holding_force_n(0.0));
  crane.open_brake();
  for (int k = 0; k < 6000; ++k) {
    crane.step(0.0, 0.0, drive.update(-0.4, crane.state().rope_speed_mps, 1e-3), 1e-3);
    ASSERT_EQ(crane.state().cart_pos_m, 0.0);
    ASSERT_TRUE(crane.state().stuck);
  }
  EXPECT_LT(crane.state().rope_length_m, 1.1);
  // The same lift with a held cart by the frictionless plant with an immovable cart.
  HoistingPlantParams heavy = p;
  heavy.coulomb_static_n = heavy.coulomb_sliding_n = 0.0;
  heavy.crane.cart_mass_kg = 1e12;
  HoistingCrane reference(heavy);
  reference.reset(hanging(3.0, 0.1));
  HoistDrive reference_drive(drive_for(p));
  reference_drive.enable(reference.holding_force_n(0.0));
  reference.open_brake();
  for (int k = 0; k < 6000; ++k) {
    reference.step(0.0, 0.0, reference_drive.update(-0.4, reference.state().rope_speed_mps, 1e-3),
                   1e-3);
  }
  EXPECT_NEAR(crane.state().theta_rad, reference.state().theta_rad, 1e-6);
  EXPECT_NEAR(crane.state().rope_length_m, reference.state().rope_length_m, 1e-6);
}

TEST(HoistingCrane, HoldingForceIsTheWeightAtRestAndCarriesTheSwing) {
  HoistingPlantParams p = lossless();
  p.crane.cart_mass_kg = 1e9;
  HoistingCrane crane(p);
  crane.reset(hanging(2.0, 0.0));
  const double weight = p.crane.payload_mass_kg * p.crane.gravity_mps2;
  EXPECT_NEAR(crane.holding_force_n(0.0), weight, 1e-9 * weight);
  // Pivot held: the tension is mp (g cos th + l th'^2).
  HoistingState s = hanging(2.0, 0.4);
  s.theta_dot_rad_s = 1.1;
  crane.reset(s);
  const double expected =
      p.crane.payload_mass_kg * (p.crane.gravity_mps2 * std::cos(0.4) + 2.0 * 1.21);
  EXPECT_NEAR(crane.holding_force_n(0.0), expected, 1e-6 * expected);
}

TEST(HoistingCrane, RejectsBadParametersStatesAndTheEndsOfTheRope) {
  HoistingPlantParams p;
  p.drum_mass_kg = -1.0;
  EXPECT_THROW(HoistingCrane{p}, std::invalid_argument);
  p = HoistingPlantParams{};
  p.max_rope_length_m = 0.05;
  EXPECT_THROW(HoistingCrane{p}, std::invalid_argument);
  HoistingCrane crane(HoistingPlantParams{});
  EXPECT_THROW(crane.reset(hanging(25.0, 0.0)), std::invalid_argument);
  HoistingState moving_on_brake = hanging(2.0, 0.0);
  moving_on_brake.rope_speed_mps = 0.1;
  EXPECT_THROW(crane.reset(moving_on_brake), std::invalid_argument);
  EXPECT_THROW(crane.step(std::nan(""), 0.0, 0.0, 1e-3), std::invalid_argument);
  // No hoist force: the load falls and pays the rope out to its end.
  crane.reset(hanging(19.0, 0.0));
  crane.open_brake();
  try {
    for (int k = 0; k < 2000; ++k) crane.step(0.0, 0.0, 0.0, 1e-3);
    FAIL() << "the rope did not run out";
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("rope length"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace antisway::sim
