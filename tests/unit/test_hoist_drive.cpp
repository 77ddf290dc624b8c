// Tests of the hoist drive's speed loop on the hoisting plant: its step response against the
// closed-loop transfer function worked out by hand (first order for a P loop, the PI loop's two
// real roots), the holding brake, and its speed, acceleration and force limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tools/sim/crane_with_hoist.hpp"
#include "tools/sim/hoist_drive.hpp"
#include "tools/sim/hoisting_crane.hpp"

namespace antisway::sim {
namespace {

constexpr double kLoop = 1e-4;  // the drive's loop period

// A vertical rope under a cart that cannot move: on l the plant is the rigid mass
// (mp + m_h) l'' = mp g - F_h, the textbook load of a speed loop.
HoistingPlantParams rigid_load() {
  HoistingPlantParams p;
  p.crane.cart_mass_kg = 1e9;
  p.crane.cart_viscous_friction_ns_per_m = 0.0;
  p.drum_mass_kg = 4.0;
  return p;
}

HoistingState hanging(double length_m) {
  HoistingState s;
  s.rope_length_m = length_m;
  return s;
}

// Rope speed after a step of the reference from standstill, sampled every loop period.
std::vector<double> step_response(const HoistingPlantParams& p, const HoistDriveParams& d,
                                  double reference_mps, double duration_s) {
  CraneWithHoist crane(p, d, kLoop);
  crane.reset(hanging(5.0));
  crane.set_hoist_enabled(true, 0.0);
  std::vector<double> speeds;
  for (int k = 0; k * kLoop < duration_s; ++k) {
    crane.step(0.0, 0.0, reference_mps, kLoop);
    speeds.push_back(crane.plant().state().rope_speed_mps);
  }
  return speeds;
}

HoistDriveParams instant_ramp(double integral_corner_rad_s) {
  HoistDriveParams d;
  d.tuned_mass_kg = 14.0;  // payload 10 kg + drum 4 kg
  d.integral_corner_rad_s = integral_corner_rad_s;
  d.max_accel_mps2 = 1e6;  // the ramp reaches the reference in the first loop period
  return d;
}

TEST(HoistDrive, PLoopStepIsFirstOrderAtTheSpeedBandwidth) {
  // Kp = m_t wb on the mass m_t: v / vr = wb / (s + wb), v(t) = vr (1 - exp(-wb t)).
  const HoistDriveParams d = instant_ramp(0.0);
  const std::vector<double> v = step_response(rigid_load(), d, 0.3, 0.5);
  double worst = 0.0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double t = (k + 1) * kLoop;
    worst = std::max(worst, std::abs(v[k] - 0.3 * (1.0 - std::exp(-d.speed_bandwidth_rad_s * t))));
  }
  // The loop's sample-and-hold delays it by ~h/2: an error ~ vr wb h / 2 = 3e-4 m/s.
  EXPECT_LT(worst, 1e-3 * 0.3);
}

TEST(HoistDrive, PLoopOnALighterLoadIsFasterByTheMassRatio) {
  // Tuned for 14 kg, carrying 3 kg + 4 kg: the pole moves to Kp / 7 kg = 2 wb.
  HoistingPlantParams p = rigid_load();
  p.crane.payload_mass_kg = 3.0;
  const HoistDriveParams d = instant_ramp(0.0);
  const std::vector<double> v = step_response(p, d, -0.3, 0.2);
  const double pole = d.tuned_mass_kg * d.speed_bandwidth_rad_s / 7.0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double t = (k + 1) * kLoop;
    ASSERT_NEAR(v[k], -0.3 * (1.0 - std::exp(-pole * t)), 2e-3 * 0.3) << "t = " << t;
  }
}

TEST(HoistDrive, PiLoopStepFollowsItsTwoRealRootsAndRisesInAboutOneOverTheBandwidth) {
  // m_t v'' + Kp v' + Ki v = Kp vr' + Ki vr. For the error e = vr - v after the step:
  // e'' + wb e' + wb wi e = 0, e(0) = vr, e'(0) = -wb vr (the P part's first kick), so
  // e = A exp(s1 t) + B exp(s2 t), s1,2 = (-wb +- sqrt(wb^2 - 4 wb wi)) / 2.
  const HoistDriveParams d = instant_ramp(2.0);
  const double wb = d.speed_bandwidth_rad_s, wi = d.integral_corner_rad_s, vr = 0.4;
  const double root = std::sqrt(wb * wb - 4.0 * wb * wi);
  const double s1 = 0.5 * (-wb + root), s2 = 0.5 * (-wb - root);
  const double a = vr * (-wb - s2) / (s1 - s2), b = vr - a;
  const std::vector<double> v = step_response(rigid_load(), d, vr, 2.0);
  double t63 = -1.0, peak = 0.0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double t = (k + 1) * kLoop;
    const double expected = vr - (a * std::exp(s1 * t) + b * std::exp(s2 * t));
    ASSERT_NEAR(v[k], expected, 1e-3 * vr) << "t = " << t;
    if (t63 < 0.0 && v[k] >= (1.0 - std::exp(-1.0)) * vr) t63 = t;
    peak = std::max(peak, v[k]);
  }
  // From the roots: t63 = 0.047 s against 1 / wb = 0.05 s; overshoot 7 % (the price of wi).
  EXPECT_NEAR(t63, 1.0 / wb, 0.1 / wb);
  EXPECT_NEAR(peak / vr, 1.07, 0.01);
  EXPECT_NEAR(v.back(), vr, 2e-3 * vr);  // the integrator removes the error at the end
}

TEST(HoistDrive, IntegratorTakesOverTheDrumFrictionAndTheSpeedSettles) {
  // Viscous drum friction 30 Ns/m is a load the P part alone would leave as a speed error
  // Ch vr / (Kp + Ch); the integrator removes it.
  HoistingPlantParams p = rigid_load();
  p.hoist_friction_ns_per_m = 30.0;
  HoistDriveParams d = instant_ramp(0.0);
  const double kp = d.tuned_mass_kg * d.speed_bandwidth_rad_s;
  EXPECT_NEAR(step_response(p, d, 0.4, 1.0).back(), 0.4 * kp / (kp + 30.0), 1e-4);
  d.integral_corner_rad_s = 2.0;
  EXPECT_NEAR(step_response(p, d, 0.4, 6.0).back(), 0.4, 1e-4);
}

TEST(HoistDrive, TheBrakeHoldsTheLengthWhileDisabledAndTheDriveTakesOverWithoutASag) {
  HoistingPlantParams p;  // Table I's cart and payload, free to travel and swing
  p.drum_mass_kg = 4.0;
  HoistDriveParams d;
  d.tuned_mass_kg = 14.0;
  CraneWithHoist crane(p, d, kLoop);
  HoistingState s = hanging(3.0);
  s.theta_rad = 0.2;
  crane.reset(s);
  // Disabled: travel and swing, the reference says lower at full speed: the brake holds.
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(crane.step(60.0 * std::sin(0.0005 * k), 0.0, 0.5, 1e-3), 0.0);
    ASSERT_EQ(crane.plant().state().rope_length_m, 3.0);
    ASSERT_EQ(crane.plant().state().rope_speed_mps, 0.0);
  }
  ASSERT_GT(std::abs(crane.plant().state().cart_pos_m), 0.1);
  // Enabled with a zero reference while swinging: the preloaded integrator holds the load.
  crane.set_hoist_enabled(true, 0.0);
  EXPECT_FALSE(crane.plant().state().brake_closed);
  double worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    crane.step(0.0, 0.0, 0.0, 1e-3);
    worst = std::max(worst, std::abs(crane.plant().state().rope_length_m - 3.0));
  }
  // The swing's tension ripple (mp l th'^2 and mp g (1 - cos th), ~6 N at 0.2 rad) through
  // Kp = 280 Ns/m and Ki = 560 N/m: millimetres, not the free fall of an unloaded drive. (A
  // 0.8 rad swing moves the tension by 100 N and the rope by 14 cm with this 20 rad/s loop.)
  EXPECT_LT(worst, 0.01);
  // Disabled while lowering at 0.3 m/s: the rope stops at once and stays put.
  for (int k = 0; k < 2000; ++k) crane.step(0.0, 0.0, 0.3, 1e-3);
  ASSERT_NEAR(crane.plant().state().rope_speed_mps, 0.3, 0.02);
  crane.set_hoist_enabled(false, 0.0);
  const double held = crane.plant().state().rope_length_m;
  EXPECT_EQ(crane.plant().state().rope_speed_mps, 0.0);
  EXPECT_GT(crane.plant().brake_dissipated_j(), 0.0);
  for (int k = 0; k < 1000; ++k) crane.step(0.0, 0.0, 0.3, 1e-3);
  EXPECT_EQ(crane.plant().state().rope_length_m, held);
}

TEST(HoistDrive, RampsTheReferenceAtTheAccelerationLimitUpToTheSpeedLimit) {
  HoistDriveParams d;  // 0.5 m/s, 0.5 m/s^2
  HoistDrive drive(d);
  drive.enable(98.1);
  double previous = 0.0;
  for (int k = 1; k <= 2000; ++k) {
    drive.update(-2.0, 0.0, 1e-3);  // a reference beyond the limit, upwards
    const double expected = std::max(-0.5, -0.5 * 1e-3 * k);
    ASSERT_NEAR(drive.ramped_reference_mps(), expected, 1e-12) << k;
    ASSERT_GE(drive.ramped_reference_mps() - previous, -0.5 * 1e-3 - 1e-15);
    previous = drive.ramped_reference_mps();
  }
  drive.disable();
  EXPECT_EQ(drive.ramped_reference_mps(), 0.0);
  EXPECT_EQ(drive.update(-0.3, 0.0, 1e-3), 0.0);  // disabled: no force, the brake holds
}

TEST(HoistDrive, TheRopeFollowsTheRampAsTheLoopsTransferFunctionSays) {
  // The speed error e = vr - v obeys e'' + wb e' + wb wi e = vr''. The ramp at the acceleration
  // limit a up to the speed limit has vr'' = a delta(t) - a delta(t - T), T = v_max / a, so
  // e = a (g(t) - g(t - T)) with the impulse response g = (exp(s1 t) - exp(s2 t)) / (s1 - s2).
  HoistingPlantParams p = rigid_load();
  HoistDriveParams d;
  d.tuned_mass_kg = 14.0;
  CraneWithHoist crane(p, d, kLoop);
  crane.reset(hanging(6.0));
  crane.set_hoist_enabled(true, 0.0);
  const double wb = d.speed_bandwidth_rad_s, wi = d.integral_corner_rad_s;
  const double root = std::sqrt(wb * wb - 4.0 * wb * wi);
  const double s1 = 0.5 * (-wb + root), s2 = 0.5 * (-wb - root);
  const auto g = [&](double t) {
    return t <= 0.0 ? 0.0 : (std::exp(s1 * t) - std::exp(s2 * t)) / (s1 - s2);
  };
  const double a = -d.max_accel_mps2, ramp_end_s = d.max_speed_mps / d.max_accel_mps2;
  double max_speed = 0.0, max_accel = 0.0, previous = 0.0;
  for (int k = 1; k <= 4000; ++k) {
    crane.step(0.0, 0.0, -3.0, 1e-3);  // beyond the speed limit, upwards
    const double t = k * 1e-3;
    const double vr = std::max(a * t, -d.max_speed_mps);
    const double expected = vr - a * (g(t) - g(t - ramp_end_s));
    const double v = crane.plant().state().rope_speed_mps;
    ASSERT_NEAR(v, expected, 2e-3 * d.max_speed_mps) << "t = " << t;
    max_speed = std::max(max_speed, std::abs(v));
    max_accel = std::max(max_accel, std::abs(v - previous) / 1e-3);
    previous = v;
  }
  // The limits are the ramp's: the loop adds the overshoot of its zero (measured: 3.7 % in
  // speed, 7 % in acceleration, the step overshoot of the same transfer function).
  EXPECT_LT(max_speed, 1.05 * d.max_speed_mps);
  EXPECT_LT(max_accel, 1.08 * d.max_accel_mps2);
  EXPECT_NEAR(previous, -d.max_speed_mps, 1e-3);
}

TEST(HoistDrive, AtItsForceLimitTheLoadSinksAtTheUnbalancedAcceleration) {
  // 50 kg (490 N) on a drive limited to 400 N: it cannot hold, the load lowers at
  // (mp g - F_max) / (mp + m_h) whatever the reference says.
  HoistingPlantParams p = rigid_load();
  p.crane.payload_mass_kg = 50.0;
  HoistDriveParams d;
  d.tuned_mass_kg = 54.0;
  CraneWithHoist crane(p, d, kLoop);
  crane.reset(hanging(2.0));
  crane.set_hoist_enabled(true, 0.0);
  for (int k = 0; k < 500; ++k) {
    ASSERT_EQ(crane.step(0.0, 0.0, -0.2, 1e-3), d.max_force_n);
    ASSERT_LE(crane.drive().integrator_n(), d.max_force_n);
  }
  const double accel = (50.0 * p.crane.gravity_mps2 - d.max_force_n) / 54.0;
  EXPECT_NEAR(crane.plant().state().rope_speed_mps, accel * 0.5, 1e-9);
  EXPECT_NEAR(crane.plant().state().rope_length_m, 2.0 + 0.5 * accel * 0.25, 1e-9);
}

TEST(HoistDrive, DoesNotWindUpWhileSaturated) {
  // The rope cannot follow (measured speed 0, reference 0.5 down): the output falls to -F_max
  // and the integrator stops where the P part alone carries it there, I = -F_max + Kp e. When the
  // rope then moves as asked (e = 0), the output is that integrator at once, not -F_max.
  HoistDriveParams d;
  d.max_accel_mps2 = 1e6;
  HoistDrive drive(d);
  drive.enable(100.0);
  for (int k = 0; k < 20000; ++k) ASSERT_GE(drive.update(0.5, 0.0, 1e-3), -d.max_force_n);
  const double kp = d.tuned_mass_kg * d.speed_bandwidth_rad_s;
  const double ki_step = kp * d.integral_corner_rad_s * 0.5 * 1e-3;
  EXPECT_EQ(drive.update(0.5, 0.0, 1e-3), -d.max_force_n);
  EXPECT_NEAR(drive.update(0.5, 0.5, 1e-3), -d.max_force_n + kp * 0.5, ki_step + 1e-9);
}

TEST(HoistDrive, RejectsBadParametersNamingThem) {
  const auto message = [](HoistDriveParams d) {
    try {
      HoistDrive drive(d);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  HoistDriveParams d;
  d.speed_bandwidth_rad_s = 0.0;
  EXPECT_NE(message(d).find("speed_bandwidth_rad_s"), std::string::npos);
  d = HoistDriveParams{};
  d.integral_corner_rad_s = -1.0;
  EXPECT_NE(message(d).find("integral_corner_rad_s"), std::string::npos);
  d = HoistDriveParams{};
  d.max_force_n = std::nan("");
  EXPECT_NE(message(d).find("max_force_n"), std::string::npos);
  EXPECT_THROW(CraneWithHoist(HoistingPlantParams{}, HoistDriveParams{}, 0.0),
               std::invalid_argument);
  HoistDrive drive{HoistDriveParams{}};
  drive.enable(0.0);
  EXPECT_THROW(drive.update(0.1, 0.0, -1e-3), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::sim
