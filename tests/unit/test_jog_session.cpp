// The bring-up jog: its profile against the closed forms of a trapezoid, the swing it expects
// against an independent integration of the pendulum, and the session against small plants the
// test integrates itself (an ideal velocity drive, a cart with Coulomb friction pushed by force),
// with the feedback's and the inclinometer's signs right and wrong. The verdict's table is the
// physics written out by hand: the payload lags behind the cart's real motion.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "control/jog_profile.hpp"
#include "daemon/core/jog_session.hpp"

namespace antisway::core {
namespace {

constexpr double kG = 9.81;
constexpr std::int64_t kTickNs = 1'000'000;
constexpr double kDt = 1e-3;

TEST(JogProfile, TrapezoidCoversTheDistanceAtTheSpeed) {
  const control::JogProfile p(0.05, 0.05, 0.25);
  EXPECT_DOUBLE_EQ(p.peak_velocity_mps(), 0.05);
  EXPECT_DOUBLE_EQ(p.ramp_s(), 0.2);      // v / a
  EXPECT_NEAR(p.cruise_s(), 0.8, 1e-12);  // d / v - v / a
  EXPECT_NEAR(p.duration_s(), 1.2, 1e-12);
  EXPECT_NEAR(p.at(p.duration_s()).distance_m, 0.05, 1e-12);
  EXPECT_NEAR(p.at(0.1).velocity_mps, 0.025, 1e-12);
  EXPECT_NEAR(p.at(0.1).distance_m, 0.5 * 0.25 * 0.01, 1e-12);
  EXPECT_DOUBLE_EQ(p.at(0.5).accel_mps2, 0.0);
  EXPECT_DOUBLE_EQ(p.at(1.1).accel_mps2, -0.25);
  EXPECT_DOUBLE_EQ(p.at(5.0).velocity_mps, 0.0);
  // The integral of the velocity is the distance (trapezoid rule at 1 ms).
  double x = 0.0;
  for (double t = 0.0; t < p.duration_s(); t += kDt) {
    x += 0.5 * (p.at(t).velocity_mps + p.at(t + kDt).velocity_mps) * kDt;
  }
  EXPECT_NEAR(x, 0.05, 1e-6);
}

TEST(JogProfile, ShortDistanceIsATriangle) {
  const control::JogProfile p(0.2, 0.01, 0.25);
  EXPECT_NEAR(p.peak_velocity_mps(), std::sqrt(0.01 * 0.25), 1e-12);  // 0.05 < 0.2
  EXPECT_DOUBLE_EQ(p.cruise_s(), 0.0);
  EXPECT_NEAR(p.at(p.duration_s()).distance_m, 0.01, 1e-12);
}

TEST(JogProfile, RefusesNonPositiveArguments) {
  EXPECT_THROW(control::JogProfile(0.0, 0.05, 0.25), std::invalid_argument);
  EXPECT_THROW(control::JogProfile(0.05, -1.0, 0.25), std::invalid_argument);
  EXPECT_THROW(control::JogProfile(0.05, 0.05, NAN), std::invalid_argument);
}

// theta'' = -(g/l) theta - a/l by RK4 at 0.1 ms: the independent truth for the expected swing.
double pendulum_peak_after_ramp(double a, double ramp_s, double l) {
  double th = 0.0, om = 0.0, peak = 0.0;
  const double h = 1e-4;
  const auto f = [&](double t, double theta) { return -kG / l * theta - (t < ramp_s ? a : 0) / l; };
  for (double t = 0.0; t < ramp_s + 10.0; t += h) {
    const double k1t = om, k1o = f(t, th);
    const double k2t = om + 0.5 * h * k1o, k2o = f(t + 0.5 * h, th + 0.5 * h * k1t);
    const double k3t = om + 0.5 * h * k2o, k3o = f(t + 0.5 * h, th + 0.5 * h * k2t);
    const double k4t = om + h * k3o, k4o = f(t + h, th + h * k3t);
    th += h / 6 * (k1t + 2 * k2t + 2 * k3t + k4t);
    om += h / 6 * (k1o + 2 * k2o + 2 * k3o + k4o);
    if (t > ramp_s) peak = std::max(peak, std::abs(th));
  }
  return peak;
}

TEST(JogProfile, SwayAmplitudeAfterTheRampIsThePendulums) {
  for (const double l : {0.5, 1.5, 10.0}) {
    const control::JogProfile p(0.05, 0.5, 0.25);
    const double omega = std::sqrt(kG / l);
    EXPECT_NEAR(p.sway_amplitude_after_ramp_rad(omega, kG),
                pendulum_peak_after_ramp(0.25, p.ramp_s(), l), 2e-5)
        << "rope " << l << " m";
  }
}

JogConfig config(drivers::cia402::Mode mode) {
  JogConfig c;
  c.drive_mode = mode;
  c.rope_length_m = 1.5;
  c.moving_mass_kg = 48.0;
  c.speed_loop.kp = 1800.0;
  c.speed_loop.ti_s = 0.2778;
  c.speed_loop.td_s = 0.0;
  return c;
}

// A pendulum hanging from the cart (small angles), driven by the cart's true acceleration, and
// the inclinometer's sign.
struct Pendulum {
  double l = 1.5, theta = 0.0, theta_dot = 0.0;
  void step(double cart_accel) {
    theta_dot += kDt * (-kG / l * theta - cart_accel / l);
    theta += kDt * theta_dot;
  }
};

struct JogRun {
  JogReport report;
  JogSetpoint last;
  double true_travel_m = 0.0;
  double max_true_speed_mps = 0.0;
  double max_true_sway_rad = 0.0;
};

// The session driving a plant: `csv` an ideal velocity drive (the cart follows the target
// velocity), else a 48 kg cart with 150 N of Coulomb friction pushed by the force. The drive
// reports `feedback_sign` times the truth, the inclinometer `theta_sign` times the truth, and the
// cart physically moves `mounting` times the way the drive is told (a wrong invert_direction).
JogRun run(drivers::cia402::Mode mode, double speed, double distance, double feedback_sign,
           double theta_sign, double mounting = 1.0) {
  JogSession s(config(mode));
  Pendulum pend;
  const bool csv = mode == drivers::cia402::Mode::kCyclicSynchronousVelocity;
  double x = 0.0, v = 0.0;  // the truth, along +x
  JogMeasurement m;
  m.now_ns = 0;
  const JogRequest request{1, speed, distance};
  EXPECT_EQ(s.refusal(request, m), nullptr);
  s.start(request, m);
  JogRun r;
  for (int i = 0; i < 20000 && s.active(); ++i) {
    m.now_ns += kTickNs;
    m.position_m = feedback_sign * mounting * x;
    m.velocity_mps = feedback_sign * mounting * v;
    m.theta_rad = theta_sign * pend.theta;
    m.theta_new = i % 10 == 0;  // a 10 ms inclinometer
    r.last = s.tick(m);
    const double v_before = v;
    if (csv) {
      v = mounting * r.last.velocity_mps;
    } else {
      const double force = mounting * r.last.force_n;
      const double friction =
          std::abs(v) > 1e-6 ? 150.0 * (v > 0 ? 1 : -1) : std::clamp(force, -150.0, 150.0);
      v += kDt * (force - friction) / 48.0;
    }
    pend.step((v - v_before) / kDt);
    x += kDt * v;
    r.max_true_speed_mps = std::max(r.max_true_speed_mps, std::abs(v));
    r.max_true_sway_rad = std::max(r.max_true_sway_rad, std::abs(pend.theta));
  }
  r.report = s.report();
  r.true_travel_m = x;
  return r;
}

TEST(JogSession, VelocityModeMovesTheDistanceAndSeesALaggingPayload) {
  const JogRun r = run(drivers::cia402::Mode::kCyclicSynchronousVelocity, 0.05, 0.05, 1, 1);
  EXPECT_EQ(r.report.phase, JogPhase::kDone) << r.report.reason;
  EXPECT_TRUE(r.last.finished);
  EXPECT_TRUE(r.last.return_to_ready);
  EXPECT_NEAR(r.true_travel_m, 0.05, 1e-3);
  EXPECT_NEAR(r.report.travel_m, 0.05, 1e-3);
  EXPECT_NEAR(r.report.mean_velocity_mps, 0.05, 1e-3);
  EXPECT_GT(r.report.sway_correlation, 0.9);
  // The swing the test's pendulum really made (sampled every 10 ms by the session), and the
  // session's own model of it.
  EXPECT_NEAR(r.report.sway_peak_rad, r.max_true_sway_rad, 0.03 * r.max_true_sway_rad);
  EXPECT_NEAR(r.report.expected_sway_rad, r.max_true_sway_rad, 0.03 * r.max_true_sway_rad);
  const JogVerdict v = jog_verdict(r.report, true);
  EXPECT_EQ(v.encoder, EncoderFinding::kAgrees);
  EXPECT_EQ(v.sway, SwayFinding::kLags);
  EXPECT_EQ(v.change_invert_direction, false);
  EXPECT_EQ(v.change_invert_sign, false);
}

TEST(JogSession, BackwardJogMovesBackward) {
  const JogRun r = run(drivers::cia402::Mode::kCyclicSynchronousVelocity, -0.05, 0.05, 1, 1);
  EXPECT_EQ(r.report.phase, JogPhase::kDone);
  EXPECT_NEAR(r.true_travel_m, -0.05, 1e-3);
  EXPECT_EQ(jog_verdict(r.report, true).encoder, EncoderFinding::kAgrees);
  EXPECT_GT(r.report.sway_correlation, 0.9);
}

TEST(JogSession, InvertedInclinometerShowsAsAPayloadAhead) {
  const JogRun r = run(drivers::cia402::Mode::kCyclicSynchronousVelocity, 0.05, 0.05, 1, -1);
  EXPECT_LT(r.report.sway_correlation, -0.9);
  EXPECT_FALSE(r.last.return_to_ready);  // the scheme would push the swing: quick stop
  const JogVerdict v = jog_verdict(r.report, true);
  EXPECT_EQ(v.sway, SwayFinding::kLeads);
  EXPECT_EQ(v.change_invert_direction, false);
  EXPECT_EQ(v.change_invert_sign, true);
}

TEST(JogSession, WrongInvertDirectionAgreesOnTheEncoderAndNeedsTheOperatorsEyes) {
  // The drive turns the wrong way and counts it as commanded: its feedback agrees with the
  // command; the payload lags behind the *real* motion, which went the other way.
  const JogRun r = run(drivers::cia402::Mode::kCyclicSynchronousVelocity, 0.05, 0.05,
                       /*feedback_sign=*/1, /*theta_sign=*/1, /*mounting=*/-1);
  EXPECT_NEAR(r.true_travel_m, -0.05, 1e-3);
  EXPECT_NEAR(r.report.travel_m, 0.05, 1e-3);
  EXPECT_LT(r.report.sway_correlation, -0.9);
  const JogVerdict v = jog_verdict(r.report, false);  // the operator saw it go the other way
  EXPECT_EQ(v.encoder, EncoderFinding::kAgrees);
  EXPECT_EQ(v.change_invert_direction, true);
  EXPECT_EQ(v.change_invert_sign, false);
  // Without the operator's answer nothing is claimed.
  EXPECT_FALSE(jog_verdict(r.report, std::nullopt).change_invert_direction.has_value());
}

TEST(JogSession, TorqueModeWithCoulombFrictionMovesAboutTheDistance) {
  const JogRun r = run(drivers::cia402::Mode::kCyclicSynchronousTorque, 0.05, 0.05, 1, 1);
  EXPECT_EQ(r.report.phase, JogPhase::kDone) << r.report.reason;
  EXPECT_TRUE(r.last.return_to_ready);
  EXPECT_NEAR(r.true_travel_m, 0.05, 0.005);  // static friction made up by the path's loop
  EXPECT_LT(r.max_true_speed_mps, 0.05 * 1.5);
  EXPECT_GT(r.report.sway_correlation, 0.9);
}

TEST(JogSession, TorqueModeWithReversedFeedbackCannotRunAwayAndEndsWithAQuickStop) {
  // Position and velocity actual of the wrong sign (the drive's polarity): a signed velocity loop
  // would push ever harder; on the magnitude the cart still makes about the jog's move.
  const JogRun r = run(drivers::cia402::Mode::kCyclicSynchronousTorque, 0.05, 0.05, -1, 1);
  EXPECT_NEAR(r.true_travel_m, 0.05, 0.005);
  EXPECT_LT(r.max_true_speed_mps, 0.05 * 1.5);
  EXPECT_EQ(r.report.phase, JogPhase::kDone);
  EXPECT_TRUE(r.last.finished);
  EXPECT_FALSE(r.last.return_to_ready);  // no scheme may run on this feedback
  EXPECT_TRUE(r.report.drive_disabled);
  EXPECT_EQ(jog_verdict(r.report, true).encoder, EncoderFinding::kReversed);
}

TEST(JogSession, RefusesWhatCannotShowTheSignsOrIsTooFast) {
  JogSession s(config(drivers::cia402::Mode::kCyclicSynchronousVelocity));
  JogMeasurement at;
  EXPECT_NE(s.refusal({1, 0.3, 0.05}, at), nullptr);  // above the jog's 0.25 m/s
  EXPECT_NE(s.refusal({1, 0.05, 2.0}, at), nullptr);  // above its 1 m
  EXPECT_NE(s.refusal({1, 0.0, 0.05}, at), nullptr);
  EXPECT_NE(s.refusal({1, 0.002, 0.05}, at), nullptr);  // swing 0.014 deg: too gentle
  // A swing already there of 0.5 deg against the jog's 0.74 deg (a third of it is the limit).
  at.theta_rad = 0.5 * std::numbers::pi / 180.0;
  EXPECT_NE(s.refusal({1, 0.05, 0.05}, at), nullptr);
  at.theta_rad = 0.1 * std::numbers::pi / 180.0;
  EXPECT_EQ(s.refusal({1, 0.05, 0.05}, at), nullptr);
}

TEST(JogSession, ACartFasterThanTwiceTheJogIsQuickStopped) {
  JogSession s(config(drivers::cia402::Mode::kCyclicSynchronousVelocity));
  JogMeasurement m;
  s.start({1, 0.05, 0.05}, m);
  m.now_ns = 50 * kTickNs;
  m.velocity_mps = -0.2;  // faster than 2 * 0.05 + 0.05, whatever its sign
  const JogSetpoint sp = s.tick(m);
  EXPECT_TRUE(sp.finished);
  EXPECT_FALSE(sp.return_to_ready);
  EXPECT_EQ(s.report().phase, JogPhase::kAborted);
}

TEST(JogSession, ACartThatDoesNotComeToRestIsQuickStopped) {
  JogConfig c = config(drivers::cia402::Mode::kCyclicSynchronousVelocity);
  c.settle_timeout_s = 1.0;
  JogSession s(c);
  JogMeasurement m;
  s.start({1, 0.05, 0.05}, m);
  JogSetpoint sp;
  for (int i = 1; i < 4000 && !sp.finished; ++i) {
    m.now_ns = i * kTickNs;
    m.velocity_mps = 0.03;  // creeping on after the profile ended
    sp = s.tick(m);
  }
  EXPECT_TRUE(sp.finished);
  EXPECT_FALSE(sp.return_to_ready);
  EXPECT_EQ(s.report().phase, JogPhase::kAborted);
  EXPECT_NEAR(s.report().elapsed_s, 1.2 + 1.0, 0.01);  // the profile, then the timeout
}

// The verdict's table by hand: the payload lags behind the cart's real motion; the real motion
// is the command's when the operator says so, else the opposite.
TEST(JogVerdict, TableOfTheFourCases) {
  JogReport r;
  r.phase = JogPhase::kDone;
  r.speed_mps = 0.05;
  r.distance_m = 0.05;
  r.travel_m = 0.05;
  r.theta_samples = 100;
  struct Case {
    bool moved_as_told;
    double correlation;
    bool change_direction, change_sign;
  };
  for (const Case c : {Case{true, 0.9, false, false}, Case{true, -0.9, false, true},
                       Case{false, -0.9, true, false}, Case{false, 0.9, true, true}}) {
    r.sway_correlation = c.correlation;
    const JogVerdict v = jog_verdict(r, c.moved_as_told);
    EXPECT_EQ(v.change_invert_direction, c.change_direction);
    EXPECT_EQ(v.change_invert_sign, c.change_sign);
  }
  r.sway_correlation = 0.2;
  EXPECT_EQ(jog_verdict(r, true).sway, SwayFinding::kInconclusive);
  EXPECT_FALSE(jog_verdict(r, true).change_invert_sign.has_value());
  r.travel_m = 0.005;  // a tenth of the distance
  EXPECT_EQ(jog_verdict(r, true).encoder, EncoderFinding::kNoMotion);
}

}  // namespace
}  // namespace antisway::core
