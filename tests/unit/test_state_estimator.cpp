// The Kalman estimator on the 1 ms model, run against the nonlinear plant of section V (heavier
// cart, other viscous friction, 150 N Coulomb stick-slip) through the simulated sensor chain
// (noisy, quantised, inclinometer 10 ms late). Truth is the plant's own state.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "control/state_estimator.hpp"
#include "tools/sim/nonlinear_crane.hpp"
#include "tools/sim/sensors.hpp"

namespace antisway {
namespace {

constexpr double kPeriod = 1e-3;

sim::PlantParams section_v_plant() {
  sim::PlantParams p;
  p.crane.cart_mass_kg = 49.4;
  p.crane.cart_viscous_friction_ns_per_m = 10.0;
  p.coulomb_static_n = 150.0;
  p.coulomb_sliding_n = 150.0;
  return p;
}

// The estimator's model is Table I (38 kg, 20 Ns/m): it does not know the plant's mismatch.
control::EstimatorConfig matched_to(const sim::SensorParams& s) {
  control::EstimatorConfig c;
  c.period_s = kPeriod;
  // A quantiser of step q adds q^2/12 of variance.
  const auto std_of = [](const sim::SensorChannelParams& ch) {
    return std::sqrt(ch.noise_std * ch.noise_std + ch.resolution * ch.resolution / 12.0);
  };
  c.cart_position_noise_m = std_of(s.cart_position);
  c.cart_velocity_noise_mps = std_of(s.cart_velocity);
  c.theta_noise_rad = std_of(s.theta);
  c.theta_delay_steps = s.theta.delay_samples;
  return c;
}

// Pushes back and forth, coasts to a stop (the cart sticks while the load swings), sways, and
// takes an external 500 N kick the model knows nothing about.
double drive_force(double t) {
  if (t < 1.0) return 0.0;
  if (t < 3.0) return 175.0;
  if (t < 5.0) return 0.0;
  if (t < 9.0) return 200.0 * std::sin(2.0 * std::numbers::pi * 0.25 * (t - 5.0));
  if (t < 12.0) return -40.0;
  return 0.0;
}
double disturbance(double t) { return (t >= 9.5 && t < 9.8) ? 300.0 : 0.0; }

struct Errors {
  double theta_rms = 0.0, theta_dot_rms = 0.0, cart_vel_rms = 0.0;
  double theta_max = 0.0, theta_dot_max = 0.0;
  double raw_theta_rms = 0.0;  // of the delayed inclinometer reading itself
  double true_theta_max = 0.0, true_theta_dot_rms = 0.0;
  int samples = 0;
  void add(const sim::PlantState& s, const control::State& e, double reading) {
    const double et = e(control::kTheta) - s.theta_rad;
    const double ew = e(control::kThetaDot) - s.theta_dot_rad_s;
    const double ev = e(control::kCartVel) - s.cart_vel_mps;
    theta_rms += et * et;
    theta_dot_rms += ew * ew;
    cart_vel_rms += ev * ev;
    theta_max = std::max(theta_max, std::abs(et));
    theta_dot_max = std::max(theta_dot_max, std::abs(ew));
    raw_theta_rms += (reading - s.theta_rad) * (reading - s.theta_rad);
    true_theta_max = std::max(true_theta_max, std::abs(s.theta_rad));
    true_theta_dot_rms += s.theta_dot_rad_s * s.theta_dot_rad_s;
    ++samples;
  }
  void finish() {
    for (double* v :
         {&theta_rms, &theta_dot_rms, &cart_vel_rms, &raw_theta_rms, &true_theta_dot_rms}) {
      *v = std::sqrt(*v / samples);
    }
  }
};

struct RunOptions {
  control::State initial_estimate = control::State::Zero();
  double outage_from_s = -1.0, outage_to_s = -1.0;  // theta_valid = false in [from, to)
  double score_from_s = 0.0, score_to_s = 15.0;
  int estimator_delay_steps = -1;  // -1: the sensors' delay
  // The inclinometer's readings reach the estimator this many periods after the drive's (its
  // answers drained a tick or two late), on top of its own delay; told to it as their age, or not.
  int theta_age_steps = 0;
  bool age_given = true;
  bool section_v_plant = true;  // false: the plant the estimator models (Table I, no Coulomb)
};

Errors run(const RunOptions& o, Errors* during_outage = nullptr) {
  const sim::SensorParams sensor_params;  // the device defaults
  control::EstimatorConfig config = matched_to(sensor_params);
  if (o.estimator_delay_steps >= 0) config.theta_delay_steps = o.estimator_delay_steps;
  const int oldest = o.theta_age_steps;
  config.max_theta_age_steps = std::max(config.max_theta_age_steps, oldest);
  control::StateEstimator estimator(config);
  estimator.reset(o.initial_estimate);
  sim::NonlinearCrane plant(o.section_v_plant ? section_v_plant() : sim::PlantParams{});
  plant.reset(sim::PlantState{});
  sim::CraneSensors sensors(sensor_params);
  Errors errors;
  double force = 0.0;
  std::vector<sim::SensorReadings> in_transit;  // oldest first
  for (int k = 1; k <= 15000; ++k) {
    const double t_start = (k - 1) * kPeriod;
    force = drive_force(t_start);
    plant.step(force, disturbance(t_start), kPeriod);
    const double t = k * kPeriod;
    in_transit.push_back(sensors.sample(plant.state()));
    if (static_cast<int>(in_transit.size()) > oldest + 1) in_transit.erase(in_transit.begin());
    // The newest reading that is old enough (the oldest there is while the queue fills).
    const int size = static_cast<int>(in_transit.size());
    const int theta_age = std::min(oldest, size - 1);
    sim::SensorReadings r = in_transit.back();
    r.theta_rad = in_transit[static_cast<std::size_t>(size - 1 - theta_age)].theta_rad;
    const bool valid = !(t >= o.outage_from_s && t < o.outage_to_s);
    estimator.predict(force);
    estimator.correct(r.cart_pos_m, r.cart_vel_mps, r.theta_rad, valid,
                      o.age_given ? theta_age : 0);
    if (t >= o.score_from_s && t < o.score_to_s)
      errors.add(plant.state(), estimator.state(), r.theta_rad);
    if (during_outage != nullptr && !valid)
      during_outage->add(plant.state(), estimator.state(), r.theta_rad);
  }
  errors.finish();
  if (during_outage != nullptr) during_outage->finish();
  return errors;
}

TEST(StateEstimator, TracksThetaAndThetaDotOfTheNonlinearPlantWithCoulombFriction) {
  const Errors e = run(RunOptions{});
  std::printf(
      "theta rms %.3g rad (max %.3g), theta_dot rms %.3g rad/s (max %.3g), "
      "cart vel rms %.3g m/s; raw delayed reading rms %.3g rad; "
      "true |theta| max %.3g rad, theta_dot rms %.3g rad/s\n",
      e.theta_rms, e.theta_max, e.theta_dot_rms, e.theta_dot_max, e.cart_vel_rms, e.raw_theta_rms,
      e.true_theta_max, e.true_theta_dot_rms);
  ASSERT_GT(e.true_theta_max, 0.15);  // a real test: large swings, many stick-slip transitions
  // Bounds (measured: theta 7.9e-5 rad, theta_dot 1.3e-3 rad/s, cart velocity 0.9e-3 m/s):
  // - theta: the reading is off by its 10 ms delay (theta_dot * 0.01 s, RMS 3.8e-3 rad here) plus
  //   3.5e-4 rad of noise; the estimate must beat even an undelayed single reading (3e-4 rad).
  // - theta_dot: a finite difference of the readings would have 0.5 rad/s of noise; 5e-3 rad/s is
  //   1.3 % of the true theta_dot RMS, so a sway-damping controller sees the rate almost exactly.
  EXPECT_LT(e.theta_rms, 3e-4);
  EXPECT_LT(e.theta_rms, 0.1 * e.raw_theta_rms);
  EXPECT_LT(e.theta_dot_rms, 5e-3);
  EXPECT_LT(e.theta_dot_rms, 0.015 * e.true_theta_dot_rms);
  EXPECT_LT(e.cart_vel_rms, 1.2e-3);  // no worse than the drive's own 1e-3 m/s reading  // no worse
                                      // than the drive's own 1e-3 m/s reading
}

TEST(StateEstimator, ModellingTheInclinometerDelayMatters) {
  RunOptions ignore_delay;
  ignore_delay.estimator_delay_steps = 0;  // treats the 10 ms late reading as current
  const Errors with = run(RunOptions{});
  const Errors without = run(ignore_delay);
  std::printf("delay ignored: theta rms %.3g rad, theta_dot rms %.3g rad/s\n", without.theta_rms,
              without.theta_dot_rms);
  EXPECT_LT(with.theta_rms, 0.2 * without.theta_rms);          // measured 0.02
  EXPECT_LT(with.theta_dot_rms, 0.4 * without.theta_dot_rms);  // measured 0.14
}

// The inclinometer's readings 2 periods behind the drive's (its answers straddling ticks), its own
// 10 ms on top: told their age, the filter compares each with its estimate of that moment, and the
// estimate is nearly that of readings on time; taken as current, each is 2 ms more delay than the
// filter models. On the plant the filter models (section V's unmodelled stick-slip would hide
// the difference in its own error), scored before the kick no model knows.
TEST(StateEstimator, ASlopeOfAKnownAgeEstimatesNearlyAsOneOnTime) {
  RunOptions on_time_run;
  on_time_run.section_v_plant = false;
  on_time_run.score_to_s = 9.5;
  RunOptions late = on_time_run;
  late.theta_age_steps = 2;
  RunOptions ignored = late;
  ignored.age_given = false;
  const Errors on_time = run(on_time_run);
  const Errors aged = run(late);
  const Errors blind = run(ignored);
  std::printf(
      "on time: theta %.3g rad, theta_dot %.3g rad/s; slope 2 periods late, age given: %.3g, "
      "%.3g; age ignored: %.3g, %.3g\n",
      on_time.theta_rms, on_time.theta_dot_rms, aged.theta_rms, aged.theta_dot_rms, blind.theta_rms,
      blind.theta_dot_rms);
  EXPECT_LT(aged.theta_rms, 1.2 * on_time.theta_rms);
  EXPECT_LT(aged.theta_rms, 0.7 * blind.theta_rms);
  EXPECT_LT(aged.theta_dot_rms, 1.2 * on_time.theta_dot_rms);
}

// Ages of 0 are the filter without ages: the same estimate from the same readings.
TEST(StateEstimator, AgesOfZeroChangeNothing) {
  control::EstimatorConfig c = matched_to(sim::SensorParams{});
  control::EstimatorConfig without = c;
  without.max_theta_age_steps = 0;
  control::StateEstimator a(c), b(without);
  for (int k = 0; k < 2000; ++k) {
    const double f = 100.0 * std::sin(0.01 * k);
    a.predict(f);
    b.predict(f);
    const double x = 1e-3 * k, v = 0.3 * std::sin(0.002 * k), th = 0.05 * std::sin(0.003 * k);
    a.correct(x, v, th, k % 7 != 0, 0);
    b.correct(x, v, th, k % 7 != 0);
  }
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a.state()(i), b.state()(i), 1e-9) << "state " << i;
}

TEST(StateEstimator, ConvergesFromAWrongInitialState) {
  RunOptions o;
  // 0.5 m, 0.3 m/s, 0.15 rad, -0.4 rad/s off while the plant is at rest; scored from 1 s on.
  o.initial_estimate = control::State(0.5, 0.3, 0.15, -0.4);
  o.score_from_s = 1.0;
  const Errors late = run(o);
  const Errors reference = run(RunOptions{});
  std::printf("wrong start, from 1 s: theta rms %.3g rad, theta_dot rms %.3g rad/s\n",
              late.theta_rms, late.theta_dot_rms);
  EXPECT_LT(late.theta_rms, 3e-4);
  EXPECT_LT(late.theta_dot_rms, 5e-3);
  EXPECT_LT(late.theta_dot_max, 2.0 * reference.theta_dot_max + 0.01);
}

TEST(StateEstimator, InclinometerOutageDoesNotDiverge) {
  RunOptions o;
  o.outage_from_s = 5.0;  // 2 s without the inclinometer while the cart is driven back and forth
  o.outage_to_s = 7.0;
  Errors outage;
  const Errors all = run(o, &outage);
  o.score_from_s = 8.0;  // recovered one second after the readings return
  const Errors after = run(o);
  std::printf(
      "outage: theta rms %.3g rad (max %.3g), theta_dot rms %.3g rad/s (max %.3g); "
      "from 8 s: theta rms %.3g, theta_dot rms %.3g\n",
      outage.theta_rms, outage.theta_max, outage.theta_dot_rms, outage.theta_dot_max,
      after.theta_rms, after.theta_dot_rms);
  // From the drive alone theta is seen only through the cart's acceleration (with the unknown
  // friction in it): bounded, a fraction of the swing, not a divergence.
  // Measured: max 2.8e-3 rad and 8.6e-3 rad/s against a 0.15 rad swing.
  EXPECT_LT(outage.theta_max, 0.01);
  EXPECT_LT(outage.theta_dot_max, 0.03);
  EXPECT_LT(after.theta_rms, 3e-4);
  EXPECT_LT(after.theta_dot_rms, 5e-3);
  EXPECT_TRUE(std::isfinite(all.theta_rms));
}

TEST(StateEstimator, FollowsAConstantSwingWithoutMotionExactly) {
  // Linear case, no noise, model = plant: a free swing is estimated with no steady error.
  control::EstimatorConfig c;
  c.theta_delay_steps = 10;
  control::StateEstimator est(c);
  sim::PlantParams p;  // Table I, no Coulomb
  sim::NonlinearCrane plant(p);
  sim::PlantState s;
  s.theta_rad = 0.002;
  s.stuck = false;
  plant.reset(s);
  double history[11] = {};
  for (double& h : history) h = 0.002;
  for (int k = 0; k < 20000; ++k) {
    plant.step(0.0, 0.0, kPeriod);
    for (int i = 0; i < 10; ++i) history[i] = history[i + 1];
    history[10] = plant.state().theta_rad;
    est.predict(0.0);
    est.correct(plant.state().cart_pos_m, plant.state().cart_vel_mps, history[0], true);
  }
  EXPECT_NEAR(est.state()(control::kTheta), plant.state().theta_rad, 2e-5);
  EXPECT_NEAR(est.state()(control::kThetaDot), plant.state().theta_dot_rad_s, 5e-5);
}

TEST(StateEstimator, RejectsBadConfiguration) {
  const auto bad = [](auto edit) {
    control::EstimatorConfig c;
    edit(c);
    return c;
  };
  EXPECT_THROW(control::StateEstimator(bad([](auto& c) { c.period_s = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(control::StateEstimator(bad([](auto& c) { c.theta_noise_rad = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(control::StateEstimator(bad([](auto& c) { c.theta_delay_steps = -1; })),
               std::invalid_argument);
  EXPECT_THROW(control::StateEstimator(bad([](auto& c) { c.force_noise_n = -1.0; })),
               std::invalid_argument);
  EXPECT_THROW(control::StateEstimator(bad([](auto& c) { c.model.cart_mass_kg = -1.0; })),
               std::invalid_argument);
}

TEST(StateEstimator, NonFiniteReadingsDoNotPoisonTheState) {
  control::StateEstimator est{control::EstimatorConfig{}};
  est.predict(std::nan(""));
  est.correct(std::nan(""), 0.0, 0.0, true);
  est.correct(0.0, 0.0, std::nan(""), true);
  EXPECT_TRUE(est.state().allFinite());
}

}  // namespace
}  // namespace antisway

namespace antisway {
namespace {

TEST(StateEstimator, AFilterThatAdoptsAnotherContinuesItsEstimate) {
  // A filter built for the same crane that adopts a running one continues it exactly (the delayed
  // angles and the unmodelled force included); one built for another rope starts from the same
  // estimate. Another inclinometer delay cannot adopt it.
  sim::SensorParams sensors;
  control::EstimatorConfig c = matched_to(sensors);
  control::StateEstimator running(c);
  running.reset(control::State::Zero());
  for (int k = 0; k < 2000; ++k) {
    running.predict(drive_force(k * kPeriod));
    running.correct(0.0001 * k, 0.1, 0.001 * std::sin(0.003 * k), k % 10 == 0);
  }
  control::StateEstimator same(c);
  same.adopt_state(running);
  control::EstimatorConfig longer = c;
  longer.model.rope_length_m = 2.0;
  control::StateEstimator other_rope(longer);
  other_rope.adopt_state(running);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(same.state()[i], running.state()[i]);
    EXPECT_EQ(other_rope.state()[i], running.state()[i]);
  }
  EXPECT_EQ(other_rope.force_disturbance_n(), running.force_disturbance_n());
  for (int k = 2000; k < 2500; ++k) {
    for (control::StateEstimator* e : {&running, &same}) {
      e->predict(drive_force(k * kPeriod));
      e->correct(0.0001 * k, 0.1, 0.001 * std::sin(0.003 * k), k % 10 == 0);
    }
    ASSERT_EQ(same.state(), running.state()) << k;
  }
  control::EstimatorConfig later = c;
  later.theta_delay_steps = c.theta_delay_steps + 5;
  control::StateEstimator other_delay(later);
  EXPECT_THROW(other_delay.adopt_state(running), std::invalid_argument);
}

}  // namespace
}  // namespace antisway
