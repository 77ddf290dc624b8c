// The shortest swing-free stop (control/swing_free_stop.hpp) against the pendulum's exact motion:
// each returned profile is driven through the closed-form solution of l th'' + g th = -a under a
// piecewise-constant cart acceleration a, which must leave the cart at rest and the load still.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "control/swing_free_stop.hpp"

namespace antisway::control {
namespace {

constexpr double kG = 9.81;

struct Motion {
  double v;       // cart velocity
  double th;      // rope angle (small)
  double th_dot;  // its rate
};

// dt_s of constant cart acceleration a: th about its equilibrium -a / g turns on the ellipse of
// the free pendulum (exact for the linear model).
Motion drive(Motion m, double a, double dt_s, double wn) {
  const double eq = -a / kG;
  const double c = std::cos(wn * dt_s);
  const double s = std::sin(wn * dt_s);
  const double d = m.th - eq;
  return Motion{m.v + a * dt_s, eq + d * c + m.th_dot / wn * s, -d * wn * s + m.th_dot * c};
}

// The load's swing amplitude in rope-angle units (sqrt(th^2 + (th' / wn)^2)).
double swing_rad(const Motion& m, double wn) { return std::hypot(m.th, m.th_dot / wn); }

Motion run_profile(const SwingFreeStop& s, double speed_mps, double wn) {
  Motion m{speed_mps, 0.0, 0.0};
  m = drive(m, -s.accel_mps2, s.first_switch_s, wn);
  m = drive(m, +s.accel_mps2, s.second_switch_s - s.first_switch_s, wn);
  return drive(m, -s.accel_mps2, s.duration_s - s.second_switch_s, wn);
}

double wn_of(double rope_m) { return std::sqrt(kG / rope_m); }

TEST(SwingFreeStop, TheProfileLeavesTheCartAtRestAndTheLoadStill) {
  // The suite's cranes (speed, drive's acceleration, rope) and a few beyond them.
  struct Case {
    double speed_mps, accel_mps2, rope_m;
  };
  for (const Case c :
       {Case{1.0, 16.8, 1.5}, Case{0.5, 1.5, 3.0}, Case{0.5, 1.2, 1.0}, Case{1.0, 1.28, 8.0},
        Case{1.0, 1.28, 12.0}, Case{2.0, 3.0, 0.5}, Case{0.1, 50.0, 20.0}}) {
    const double wn = wn_of(c.rope_m);
    const SwingFreeStop s = min_swing_free_stop(c.speed_mps, c.accel_mps2, wn);
    const Motion end = run_profile(s, c.speed_mps, wn);
    EXPECT_NEAR(end.v, 0.0, 1e-9 * c.speed_mps) << c.rope_m;
    // Against the swing a plain full-force stop leaves (about 2 A / g): smaller by 1e-9.
    EXPECT_LT(swing_rad(end, wn), 1e-9 * c.accel_mps2 / kG) << c.rope_m;
    EXPECT_DOUBLE_EQ(s.accel_mps2, c.accel_mps2) << c.rope_m;
    EXPECT_GT(s.first_switch_s, 0.0);
    EXPECT_GT(s.second_switch_s, s.first_switch_s);
    EXPECT_GT(s.duration_s, s.second_switch_s);
    // Symmetric about its middle: both braking phases equally long.
    EXPECT_NEAR(s.first_switch_s, s.duration_s - s.second_switch_s, 1e-12);
  }
}

TEST(SwingFreeStop, LongerThanBrakingAloneWhichSwingsShorterThanTheZvStop) {
  // Braking at full force alone (speed / A) leaves the load swinging; the swing-free stop is
  // longer than that and than the braking it contains, but shorter than the ZV shaper's stop
  // (half a period plus the braking time) on every one of these cranes.
  for (double rope_m : {1.0, 3.0, 8.0, 12.0}) {
    const double wn = wn_of(rope_m);
    const double speed = 1.0, accel = 1.5;
    const SwingFreeStop s = min_swing_free_stop(speed, accel, wn);
    const double rigid_s = speed / accel;
    const Motion rigid = drive(Motion{speed, 0.0, 0.0}, -accel, rigid_s, wn);
    EXPECT_GT(swing_rad(rigid, wn), 0.01) << rope_m;
    EXPECT_GT(s.duration_s, rigid_s) << rope_m;
    EXPECT_LT(s.duration_s, std::numbers::pi / wn + rigid_s) << rope_m;
  }
}

TEST(SwingFreeStop, AStiffDriveApproachesTheCubeRootLaw) {
  // delta = wn v / (2 A) -> 0: 2 sin x = sin(2 x + delta) gives x^3 = delta to first order, so the
  // stop takes 2 (2 x + delta) / wn with x = delta^(1/3).
  const double wn = wn_of(1.5);
  const double speed = 1.0;
  for (double accel : {1e3, 1e4, 1e5}) {
    const double delta = wn * speed / (2.0 * accel);
    const double x = std::cbrt(delta);
    const double expected_s = 2.0 * (2.0 * x + delta) / wn;
    EXPECT_NEAR(min_swing_free_stop(speed, accel, wn).duration_s, expected_s, 0.05 * expected_s)
        << accel;
  }
  // and shorter for every stiffer drive
  double last = 1e9;
  for (double accel : {0.5, 1.0, 2.0, 5.0, 20.0, 100.0}) {
    const double d = min_swing_free_stop(speed, accel, wn).duration_s;
    EXPECT_LT(d, last) << accel;
    last = d;
  }
}

TEST(SwingFreeStop, AWeakDriveBrakesForWholePeriods) {
  // Braking alone takes longer than a period (v / A = 1.3 T): brake for two periods at v / 2T.
  const double wn = wn_of(2.0);
  const double period_s = 2.0 * std::numbers::pi / wn;
  const double accel = 0.1;
  const double speed = 1.3 * accel * period_s;
  const SwingFreeStop s = min_swing_free_stop(speed, accel, wn);
  EXPECT_NEAR(s.duration_s, 2.0 * period_s, 1e-12);
  EXPECT_NEAR(s.accel_mps2, speed / (2.0 * period_s), 1e-12);
  const Motion end = drive(Motion{speed, 0.0, 0.0}, -s.accel_mps2, s.duration_s, wn);
  EXPECT_NEAR(end.v, 0.0, 1e-12);
  EXPECT_LT(swing_rad(end, wn), 1e-12);
}

TEST(SwingFreeStop, EitherDirectionAndRest) {
  const double wn = wn_of(3.0);
  EXPECT_DOUBLE_EQ(min_swing_free_stop(-0.5, 1.5, wn).duration_s,
                   min_swing_free_stop(0.5, 1.5, wn).duration_s);
  EXPECT_EQ(min_swing_free_stop(0.0, 1.5, wn).duration_s, 0.0);
  EXPECT_THROW(min_swing_free_stop(0.5, 0.0, wn), std::invalid_argument);
  EXPECT_THROW(min_swing_free_stop(0.5, 1.5, 0.0), std::invalid_argument);
  EXPECT_THROW(min_swing_free_stop(0.5, std::nan(""), wn), std::invalid_argument);
}

TEST(PlannedStopTime, AThirdOfThePeriodOrTheSwingFreeStopWithTheForceShare) {
  const double wn = wn_of(3.0);
  const double period_s = 2.0 * std::numbers::pi / wn;
  // The 1 t workshop crane: 1300 kg, 2000 N; 0.8 of it is 1.23 m/s^2.
  StopTimeInput in{.speed_mps = 0.5,
                   .force_limit_n = 2000.0,
                   .force_used_n = 0.0,
                   .total_mass_kg = 1300.0,
                   .wn_rad_s = wn,
                   .force_share = 0.8};
  EXPECT_DOUBLE_EQ(planned_stop_time_s(in),
                   min_swing_free_stop(0.5, 0.8 * 2000.0 / 1300.0, wn).duration_s);
  EXPECT_GT(planned_stop_time_s(in), period_s / 3.0);
  // The cancelled friction (300 N) is not the plan's: 1300 N are left.
  in.force_used_n = -300.0;
  EXPECT_DOUBLE_EQ(planned_stop_time_s(in),
                   min_swing_free_stop(0.5, 1300.0 / 1300.0, wn).duration_s);
  // More than the share cancelled: a fifth of the share is still the plan's.
  in.force_used_n = 5000.0;
  EXPECT_DOUBLE_EQ(planned_stop_time_s(in),
                   min_swing_free_stop(0.5, 0.2 * 1600.0 / 1300.0, wn).duration_s);
  // A stiff drive (the paper's crane: 1000 N on 48 kg) at a slow speed: the third of the period.
  in = StopTimeInput{.speed_mps = 0.1,
                     .force_limit_n = 1000.0,
                     .force_used_n = 0.0,
                     .total_mass_kg = 48.0,
                     .wn_rad_s = wn,
                     .force_share = 0.8};
  EXPECT_DOUBLE_EQ(planned_stop_time_s(in), period_s / 3.0);
}

}  // namespace
}  // namespace antisway::control
