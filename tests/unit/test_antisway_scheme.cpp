// The antisway scheme's pieces against hand-computed values: the disturbance feedforward, the
// at-rest rule, the stopping weights and the filter, the inclinometer-bias estimate against
// closed-form pendulum motions, and what the scheme does with them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "control/antisway_scheme.hpp"
#include "control/at_rest.hpp"
#include "control/controller_scheme.hpp"
#include "control/swing_free_stop.hpp"
#include "control/theta_bias.hpp"
#include "tests/common/scheme_fixtures.hpp"

namespace {

using namespace antisway::control;

SchemeConfig paper(SchemeKind kind) { return antisway::test::paper_scheme(kind); }
MpcPlan fake_plan() { return antisway::test::fake_plan(120.0); }

// From cruising at 1 m/s with the load swung back by 0.05 rad: the two schemes' first forces
// are the same while the button is held (w = 1) and differ by more than 1 N once it is released.
void expect_same_driving_plan_other_stopping_plan(const SchemeConfig& a, const SchemeConfig& b) {
  auto sa = make_scheme(a);
  auto sb = make_scheme(b);
  sa->reset(State::Zero());
  sb->reset(State::Zero());
  const State x(0.0, 1.0, -0.05, 0.0);
  MpcPlan pa, pb;
  ASSERT_EQ(sa->plan(x, 1.0, pa), SolveStatus::kOptimal);
  ASSERT_EQ(sb->plan(x, 1.0, pb), SolveStatus::kOptimal);
  EXPECT_DOUBLE_EQ(pa.force_n, pb.force_n);
  ASSERT_EQ(sa->plan(x, 0.0, pa), SolveStatus::kOptimal);
  ASSERT_EQ(sb->plan(x, 0.0, pb), SolveStatus::kOptimal);
  EXPECT_GT(std::abs(pa.force_n - pb.force_n), 1.0);
}

TEST(DisturbanceFeedforward, CancelsTheEstimatedForceWithinTheCap) {
  // Friction of 150 N against a forward motion is estimated as d = -150 N: the drive adds +150 N.
  EXPECT_DOUBLE_EQ(disturbance_feedforward_n(-150.0, 1000.0, 0.5), 150.0);
  EXPECT_DOUBLE_EQ(disturbance_feedforward_n(200.0, 1000.0, 0.5), -200.0);
  // Capped at 0.5 x 1000 N.
  EXPECT_DOUBLE_EQ(disturbance_feedforward_n(800.0, 1000.0, 0.5), -500.0);
  EXPECT_DOUBLE_EQ(disturbance_feedforward_n(-800.0, 1000.0, 0.5), 500.0);
  EXPECT_DOUBLE_EQ(disturbance_feedforward_n(std::nan(""), 1000.0, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(disturbance_feedforward_n(-150.0, 1000.0, 0.0), 0.0);
}

TEST(AtRest, SwingAmplitudeIsTheFreePendulumsLargestDisplacement) {
  // l = 2 m, wn = 2 rad/s, theta = 0.03 rad, theta_dot = 0.08 rad/s:
  // 2 sqrt(0.03^2 + 0.04^2) = 2 * 0.05 = 0.1 m.
  EXPECT_NEAR(swing_amplitude_m(2.0, 2.0, 0.03, 0.08), 0.1, 1e-12);
  EXPECT_NEAR(swing_amplitude_m(2.0, 2.0, -0.03, -0.08), 0.1, 1e-12);
}

TEST(AtRest, HoldsAfterTheCartAndTheLoadWereStillLongEnough) {
  AtRestConfig c;  // 1 cm/s, 5 mm, 0.25 s, release at 10 mm
  AtRestDetector d(c, 0.001);
  for (int k = 1; k < 250; ++k) ASSERT_FALSE(d.update(false, 0.002, 0.001)) << k;
  EXPECT_TRUE(d.update(false, 0.002, 0.001));  // the 250th still millisecond
  // Holding: a swing of 8 mm (under 2 x 5 mm) keeps it, 11 mm ends it.
  EXPECT_TRUE(d.update(false, 0.0, 0.008));
  EXPECT_FALSE(d.update(false, 0.0, 0.011));
  // A button resets the timer; so does one period that is not still.
  for (int k = 0; k < 200; ++k) d.update(false, 0.0, 0.001);
  EXPECT_FALSE(d.update(true, 0.0, 0.001));
  for (int k = 0; k < 200; ++k) d.update(false, 0.0, 0.001);
  EXPECT_FALSE(d.update(false, 0.02, 0.001));  // cart at 2 cm/s
  for (int k = 1; k < 250; ++k) ASSERT_FALSE(d.update(false, 0.0, 0.001));
  EXPECT_TRUE(d.update(false, 0.0, 0.001));
}

TEST(AtRest, RejectsImpossibleThresholds) {
  AtRestConfig c;
  c.swing_m = 0.0;
  EXPECT_THROW(AtRestDetector(c, 0.001), std::invalid_argument);
  c = AtRestConfig{};
  c.release_swing_factor = 0.5;
  EXPECT_THROW(AtRestDetector(c, 0.001), std::invalid_argument);
}

TEST(AntiswayWeights, StopWeighsTheSwingEnergyAsAPayloadSpeed) {
  // The paper's model: l = 1.5 m, wn = sqrt(g / l): lambda_1 = q l^2, lambda_theta = q g l.
  const CraneParams m;
  const StopWeights w = stop_weights(m, 100.0);
  EXPECT_NEAR(w.sway_rate, 100.0 * 1.5 * 1.5, 1e-9);    // 225
  EXPECT_NEAR(w.sway_angle, 100.0 * 9.81 * 1.5, 1e-9);  // 1471.5
}

TEST(AntiswayFilter, TimeConstantIsTheVelocityLoopsOwn) {
  SchemeConfig c = paper(SchemeKind::kAntisway);  // kp = 1800, M = 38 + 10 kg
  EXPECT_NEAR(disturbance_filter_time_s(c), 48.0 / 1800.0, 1e-15);
  c.antisway.pid_kp = 1227.524;  // auto tuning's (test_auto_tuning): tau = 48 / 1227.524 s
  c.antisway.pid_ti_s = 0.391;
  EXPECT_NEAR(disturbance_filter_time_s(c), 48.0 / 1227.524, 1e-15);
  EXPECT_DOUBLE_EQ(antisway_pid(c).kp, 1227.524);
  EXPECT_DOUBLE_EQ(antisway_pid(c).ti_s, 0.391);
  EXPECT_DOUBLE_EQ(antisway_pid(c).td_s, 0.0);
  c.antisway.disturbance_filter_s = 0.05;
  EXPECT_DOUBLE_EQ(disturbance_filter_time_s(c), 0.05);
}

TEST(AntiswayScheme, IsSelectableByName) {
  SchemeKind k;
  ASSERT_TRUE(scheme_from_string("antisway", k));
  EXPECT_EQ(k, SchemeKind::kAntisway);
  EXPECT_EQ(to_string(SchemeKind::kAntisway), "antisway");
  auto s = make_scheme(paper(SchemeKind::kAntisway));
  EXPECT_EQ(s->kind(), SchemeKind::kAntisway);
  EXPECT_TRUE(s->uses_mpc());
}

TEST(AntiswayScheme, AddsTheFilteredDisturbanceAsFeedforward) {
  auto with_d = make_scheme(paper(SchemeKind::kAntisway));
  auto without = make_scheme(paper(SchemeKind::kAntisway));
  with_d->reset(State::Zero());
  without->reset(State::Zero());
  // 2 s of a constant d = -150 N: the 26.7 ms filter has settled (exp(-75) ~ 0).
  for (int k = 0; k < 2000; ++k) with_d->observe_disturbance_for_tick(-150.0);
  const MpcPlan p = fake_plan();
  const State x(0.0, 0.2, 0.0, 0.0);
  const TickOutput a = with_d->tick(x, 1.0, p, 0);
  const TickOutput b = without->tick(x, 1.0, p, 0);
  EXPECT_NEAR(a.force_ff_n - b.force_ff_n, 150.0, 1e-9);
  EXPECT_NEAR(a.force_n - b.force_n, 150.0, 1e-9);
  EXPECT_DOUBLE_EQ(b.force_ff_n, 120.0);  // the plan's u_bar_1 alone
}

TEST(AntiswayScheme, FirstFilterStepIsHandComputed) {
  auto s = make_scheme(paper(SchemeKind::kAntisway));
  auto ref = make_scheme(paper(SchemeKind::kAntisway));
  s->reset(State::Zero());
  ref->reset(State::Zero());
  s->observe_disturbance_for_tick(-150.0);
  // a = T / (tau + T) = 0.001 / (0.0266667 + 0.001) = 0.036145...
  const double a = 0.001 / (48.0 / 1800.0 + 0.001);
  const TickOutput o = s->tick(State::Zero(), 1.0, fake_plan(), 0);
  const TickOutput r = ref->tick(State::Zero(), 1.0, fake_plan(), 0);
  EXPECT_NEAR(o.force_ff_n - r.force_ff_n, 150.0 * a, 1e-9);
}

TEST(AntiswayScheme, HoldsAfterAStartUntilThePressWhileTheBiasIsUnknown) {
  // After a start the cart is held (v = 0 whatever the plan) until the first press or until one
  // pendulum period (2.46 s on the paper crane) has given the inclinometer's bias.
  auto s = make_scheme(paper(SchemeKind::kAntisway));
  s->reset(State::Zero());
  const MpcPlan p = fake_plan();
  const State swung(0.0, 0.0, 0.05, 0.0);  // a reading the plan would act on
  for (int k = 0; k < 2000; ++k) {
    ASSERT_DOUBLE_EQ(s->tick(swung, 0.0, p, 0).cart_velocity_reference_mps, 0.0) << k;
  }
  EXPECT_GT(s->tick(swung, 1.0, p, 0).cart_velocity_reference_mps, 0.0);  // the press drives
  // Released again: the plan is followed (the load reads 0.05 rad: not at rest).
  EXPECT_GT(s->tick(swung, 0.0, p, 0).cart_velocity_reference_mps, 0.0);
}

TEST(AntiswayScheme, HoldsAtRestAndLetsTheCancelledForceFadeOut) {
  // A cart at rest needs no friction compensation: the friction holds it. A cancelled force kept
  // at the sliding friction's level made the 10 t crane creep backwards at about 1 cm/s for
  // seconds after its stop (the suite's industrial-10t-long-press), so in the hold it fades out
  // with the filter's own gain a = T / (tau + T) (FirstFilterStepIsHandComputed), and the
  // velocity loop starts from it alone: its integral at 0, its proportional part stopping the
  // cart, kp = M wc = 1800 N s/m on the paper's crane.
  SchemeConfig c = paper(SchemeKind::kAntisway);
  c.antisway.estimate_theta_bias = false;  // no start hold: the at-rest rule alone
  auto s = make_scheme(c);
  s->reset(State::Zero());
  const MpcPlan p = fake_plan();  // a plan that would drive: holding ignores it
  for (int k = 0; k < 2000; ++k) s->observe_disturbance_for_tick(-100.0);
  const double a = 0.001 / (48.0 / 1800.0 + 0.001);
  const double kp = 1800.0;
  const State creeping(0.0, 0.005, 0.0, 0.0);  // under at_rest.cart_speed_mps (1 cm/s)
  TickOutput o;
  int ticks = 0;
  while (!*s->at_rest()) {
    o = s->tick(creeping, 0.0, p, 0);
    ASSERT_LT(++ticks, 400);
  }
  EXPECT_EQ(ticks, 250);  // hold_after_s = 0.25 s of 1 ms ticks, then the hold
  EXPECT_DOUBLE_EQ(o.cart_velocity_reference_mps, 0.0);
  EXPECT_NEAR(o.force_ff_n, 100.0 * (1.0 - a), 1e-9);
  EXPECT_NEAR(o.force_n - o.force_ff_n, -kp * 0.005, 1e-9);
  // 100 ticks later, the cart stopped: the cancelled force has fallen by (1 - a)^100 (2.5 %), and
  // the estimate wandering at standstill changes nothing.
  for (int k = 0; k < 2000; ++k) s->observe_disturbance_for_tick(+300.0);
  for (int k = 0; k < 100; ++k) o = s->tick(State::Zero(), 0.0, p, 0);
  EXPECT_NEAR(o.force_ff_n, 100.0 * std::pow(1.0 - a, 101), 1e-9);
  EXPECT_LT(std::abs(o.force_ff_n), 3.0);
  // A press resumes driving on the plan with the new estimate.
  const TickOutput driving = s->tick(State::Zero(), 1.0, p, 0);
  EXPECT_NEAR(driving.force_ff_n, 120.0 - 300.0, 1e-6);
}

TEST(AntiswayScheme, WhileHoldingTheSwingIsJudgedAgainstTheBiasOfTheHoldsStart) {
  // The bias estimate's window still holds the braking when the hold starts; with a model error
  // (the suite's rope 25 % shorter than configured) it moved by 0.19 deg while the load hung
  // still and ended the hold: the cart then "damped" a swing that was not there. So the hold
  // keeps the bias of its start. A reading that really moves by 0.01 rad (15 mm on the 1.5 m
  // rope, over the 10 mm that end a hold) ends it, however slowly it comes (5 s, which the
  // estimate itself would follow); once the load hangs still at the new angle for the at-rest
  // time (the estimate has then taken it up), the scheme holds again.
  auto s = make_scheme(paper(SchemeKind::kAntisway));
  s->reset(State::Zero());
  const MpcPlan p = fake_plan();
  s->tick(State::Zero(), 1.0, p, 0);  // a press: no start hold
  for (int k = 0; k < 3000; ++k) s->tick(State::Zero(), 0.0, p, 0);
  ASSERT_TRUE(*s->at_rest());
  bool ended = false;
  for (int k = 1; k <= 5000; ++k) {
    s->tick(State(0.0, 0.0, 0.01 * k / 5000.0, 0.0), 0.0, p, 0);
    ended = ended || !*s->at_rest();
  }
  EXPECT_TRUE(ended);
  for (int k = 0; k < 6000; ++k) s->tick(State(0.0, 0.0, 0.01, 0.0), 0.0, p, 0);
  EXPECT_TRUE(*s->at_rest());
}

// The at-rest rule the daemon's supervisor uses (ControllerScheme::at_rest): false while the
// load swings (1 deg on the paper's 1.5 m rope: 26 mm, over antisway.at_rest.swing_m = 5 mm),
// true after hold_after_s (0.25 s = 250 PID periods) of cart and load still, false on a press.
TEST(AntiswayScheme, ReportsItsAtRestRuleToTheSupervisor) {
  SchemeConfig c = paper(SchemeKind::kAntisway);
  c.antisway.estimate_theta_bias = false;
  auto s = make_scheme(c);
  s->reset(State::Zero());
  const MpcPlan p = fake_plan();
  ASSERT_TRUE(s->at_rest().has_value());
  for (int k = 0; k < 400; ++k) s->tick(State(0, 0, 0.01745, 0), 0.0, p, 0);
  EXPECT_FALSE(*s->at_rest());
  for (int k = 0; k < 249; ++k) s->tick(State::Zero(), 0.0, p, 0);
  EXPECT_FALSE(*s->at_rest());
  s->tick(State::Zero(), 0.0, p, 0);
  s->tick(State::Zero(), 0.0, p, 0);
  EXPECT_TRUE(*s->at_rest());
  s->tick(State::Zero(), 1.0, p, 0);
  EXPECT_FALSE(*s->at_rest());
  for (SchemeKind k :
       {SchemeKind::kMpc, SchemeKind::kMpcPid, SchemeKind::kZvPid, SchemeKind::kPid}) {
    EXPECT_FALSE(make_scheme(paper(k))->at_rest().has_value()) << to_string(k);
  }
}

TEST(AntiswayScheme, OtherSchemesIgnoreTheDisturbance) {
  for (SchemeKind k :
       {SchemeKind::kMpc, SchemeKind::kMpcPid, SchemeKind::kZvPid, SchemeKind::kPid}) {
    auto a = make_scheme(paper(k));
    auto b = make_scheme(paper(k));
    a->reset(State::Zero());
    b->reset(State::Zero());
    a->observe_disturbance_for_tick(-500.0);
    a->observe_disturbance_for_plan(-500.0);
    const TickOutput oa = a->tick(State(0, 0.1, 0.01, 0), 1.0, fake_plan(), 3);
    const TickOutput ob = b->tick(State(0, 0.1, 0.01, 0), 1.0, fake_plan(), 3);
    EXPECT_EQ(oa.force_n, ob.force_n) << to_string(k);
  }
}

TEST(AntiswayScheme, StoppingPlanBrakesTheSwingHarderThanMpcPid) {
  // From cruising with the load swung back, the stopping plan (w = 0) weighs the swing; MPC-PID's
  // plan only the payload speed: the first forces differ, the driving plans (w != 0) do not.
  // antisway's plans penalise the force's deviation from the one that holds w (offset-free):
  // MPC-PID given the same force reference drives alike.
  SchemeConfig mpc_pid = paper(SchemeKind::kMpcPid);
  mpc_pid.mpc.force_reference_ns_per_m = mpc_pid.mpc.model.cart_viscous_friction_ns_per_m;
  expect_same_driving_plan_other_stopping_plan(paper(SchemeKind::kAntisway), mpc_pid);
}

TEST(AntiswayScheme, TimedStopChangesOnlyTheStoppingPlans) {
  SchemeConfig untimed = paper(SchemeKind::kAntisway);
  untimed.antisway.timed_stop = false;
  expect_same_driving_plan_other_stopping_plan(paper(SchemeKind::kAntisway), untimed);
}

// The first stopping plan after a release from `speed` (load hanging still, no bias estimate):
// the sum of its force moves weighted by their index (a force at the limit first tells little).
double first_stopping_forces(const SchemeConfig& c, double speed) {
  auto s = make_scheme(c);
  s->reset(State::Zero());
  MpcPlan p;
  EXPECT_EQ(s->plan(State(0.0, speed, 0.0, 0.0), 1.0, p), SolveStatus::kOptimal);
  EXPECT_EQ(s->plan(State(0.0, speed, 0.0, 0.0), 0.0, p), SolveStatus::kOptimal);
  double sum = 0.0;
  for (int i = 0; i < p.control_horizon; ++i)
    sum += (i + 1) * p.forces_n[static_cast<std::size_t>(i)];
  return sum;
}

TEST(AntiswayScheme, TheTimedStopEndsAtTheRulesTime) {
  // The rule's stop (planned_stop_time_s) plans as the same stop given as a fixed time in
  // pendulum periods, and not as a fixed time 0.1 period longer. On the paper's crane (1000 N on
  // 48 kg) the third of the period decides; with 50 N the swing-free stop at 0.8 x 50 N does
  // (about 0.42 T at 0.2 m/s). The horizon covers a period (103 MPC periods, as tuning: auto
  // sets it; the paper's 30 would cut both stops at 0.72 s).
  const double wn = std::sqrt(9.81 / 1.5);
  const double period_s = 2.0 * std::numbers::pi / wn;
  for (double force_limit_n : {1000.0, 50.0}) {
    SchemeConfig rule = paper(SchemeKind::kAntisway);
    rule.antisway.estimate_theta_bias = false;
    rule.mpc.prediction_horizon = 103;
    rule.mpc.limits.force_max_n = force_limit_n;
    rule.mpc.limits.force_min_n = -force_limit_n;
    const double speed = 0.2;
    const double stop_s = std::max(
        period_s / 3.0, min_swing_free_stop(speed, 0.8 * force_limit_n / 48.0, wn).duration_s);
    if (force_limit_n < 1000.0) {
      EXPECT_GT(stop_s / period_s, 0.4);
    } else {
      EXPECT_DOUBLE_EQ(stop_s, period_s / 3.0);
    }
    SchemeConfig same = rule;
    same.antisway.stop_time_periods = stop_s / period_s;
    SchemeConfig longer = rule;
    longer.antisway.stop_time_periods = stop_s / period_s + 0.1;
    const double f = first_stopping_forces(rule, speed);
    EXPECT_DOUBLE_EQ(f, first_stopping_forces(same, speed)) << force_limit_n;
    EXPECT_GT(std::abs(f - first_stopping_forces(longer, speed)), 0.1) << force_limit_n;
  }
}

// The plans of a scheme told the rope by observe_rope_length_for_plan against those of a scheme
// configured with that rope (the bias estimate, which keeps the configured rope, off in both):
// the same forces once the observation is beyond rope_update_share, the configured rope's
// before.
MpcPlan first_plans(SchemeConfig c, double configured_m, double observed_m, double w) {
  c.antisway.estimate_theta_bias = false;
  c.mpc.model.rope_length_m = configured_m;
  auto scheme = make_scheme(c);
  scheme->reset(State::Zero());
  if (observed_m > 0.0) scheme->observe_rope_length_for_plan(observed_m);
  MpcPlan p;
  // Slow enough that the timed stop's first force is not the limit (1000 N) on either rope.
  EXPECT_EQ(scheme->plan(State(0.0, 0.2, -0.01, 0.0), w, p), SolveStatus::kOptimal);
  return p;
}

TEST(AntiswayScheme, PlansWithTheObservedRopeOnceItDiffersEnough) {
  const SchemeConfig c = paper(SchemeKind::kAntisway);
  for (double w : {1.0, 0.0}) {
    const MpcPlan told = first_plans(c, 1.5, 2.0, w);
    const MpcPlan configured = first_plans(c, 2.0, 0.0, w);
    const MpcPlan nominal = first_plans(c, 1.5, 0.0, w);
    EXPECT_NEAR(told.force_n, configured.force_n, 1e-9) << "w = " << w;
    EXPECT_GT(std::abs(told.force_n - nominal.force_n), 1.0) << "w = " << w;
    // 3 % off is within rope_update_share (5 %): the configured rope's plan.
    EXPECT_EQ(first_plans(c, 1.5, 1.545, w).force_n, nominal.force_n) << "w = " << w;
  }
  SchemeConfig fixed = c;
  fixed.antisway.adapt_rope_length = false;
  EXPECT_EQ(first_plans(fixed, 1.5, 2.0, 0.0).force_n, first_plans(c, 1.5, 0.0, 0.0).force_n);
}

// With a hoist (longest_rope_m > 0) the first plan on the rope the hoist reports, moving or not.
MpcPlan first_hoisted_plan(SchemeConfig c, double rope_m, double rope_speed_mps, double w) {
  c.antisway.estimate_theta_bias = false;
  c.longest_rope_m = 3.0;
  auto scheme = make_scheme(c);
  scheme->reset(State::Zero());
  scheme->observe_rope_length_for_plan(rope_m);
  scheme->observe_rope_speed_for_plan(rope_speed_mps);
  MpcPlan p;
  EXPECT_EQ(scheme->plan(State(0.0, 0.2, -0.01, 0.0), w, p), SolveStatus::kOptimal);
  return p;
}

// With a hoist the plans are rebuilt for the rope of each period (HoistingMpc): a rope at rest at
// 3 m plans as a scheme configured for 3 m whose driving sway weight is the configured rope's
// scaled as the tuning rule scales it, (3 / 1.5)^2 (the stopping plan's weights come from the
// rope already). However small the change: no rope_update_share. The rope's speed enters the
// model (the payload moves with l' theta).
TEST(AntiswayScheme, WithAHoistPlansOnTheRopeOfEachPeriod) {
  const SchemeConfig c = paper(SchemeKind::kAntisway);
  for (const double rope_m : {3.0, 1.545}) {
    SchemeConfig configured = c;
    configured.mpc.weight_sway_rate *= (rope_m / 1.5) * (rope_m / 1.5);
    for (const double w : {1.0, 0.0}) {
      const MpcPlan hoisted = first_hoisted_plan(c, rope_m, 0.0, w);
      const MpcPlan reference = first_plans(configured, rope_m, 0.0, w);
      EXPECT_NEAR(hoisted.force_n, reference.force_n, 1e-6) << rope_m << " m, w = " << w;
      for (int i = 0; i < hoisted.substeps; ++i) {
        const auto j = static_cast<std::size_t>(i);
        EXPECT_NEAR(hoisted.substep_cart_velocity_mps[j], reference.substep_cart_velocity_mps[j],
                    1e-9);
      }
      EXPECT_GT(std::abs(hoisted.force_n - first_plans(c, 1.5, 0.0, w).force_n), 0.05)
          << rope_m << " m, w = " << w;
    }
  }
  for (const double w : {1.0, 0.0}) {
    EXPECT_GT(std::abs(first_hoisted_plan(c, 3.0, 0.5, w).force_n -
                       first_hoisted_plan(c, 3.0, 0.0, w).force_n),
              0.05)
        << "w = " << w;
  }
}

TEST(AntiswayScheme, OtherSchemesIgnoreTheObservedRope) {
  for (SchemeKind k : {SchemeKind::kMpcPid, SchemeKind::kMpc}) {
    EXPECT_EQ(first_plans(paper(k), 1.5, 2.0, 1.0).force_n,
              first_plans(paper(k), 1.5, 0.0, 1.0).force_n)
        << to_string(k);
  }
}

TEST(AntiswayScheme, RejectsImpossibleSettings) {
  SchemeConfig c = paper(SchemeKind::kAntisway);
  c.antisway.disturbance_share_max = 1.5;
  EXPECT_THROW(make_scheme(c), std::invalid_argument);
  c = paper(SchemeKind::kAntisway);
  c.antisway.stop_terminal_share = 0.0;
  EXPECT_THROW(make_scheme(c), std::invalid_argument);
  c = paper(SchemeKind::kAntisway);
  c.antisway.rope_update_share = 0.0;
  EXPECT_THROW(make_scheme(c), std::invalid_argument);
}

// A pendulum with wn = pi rad/s (T = 2 s) on a cart that is not accelerated: l = g / pi^2, no
// rope damping, so l th'' + g th = -x'' holds with the cart's acceleration alone.
CraneParams two_second_pendulum() {
  CraneParams p;
  p.gravity_mps2 = 9.81;
  p.rope_length_m = 9.81 / (std::numbers::pi * std::numbers::pi);
  p.rope_damping_nms_per_rad = 0.0;
  return p;
}

TEST(ThetaBias, ClosedFormWindow) {
  // T = 2 s, dv = 0.3924 m/s: <th_true> = -0.3924 / (9.81 * 2) = -0.02 rad; a mean reading of
  // 0.01 rad then holds a bias of 0.03 rad.
  const CraneParams p = two_second_pendulum();
  EXPECT_NEAR(theta_bias_from_window(p, 2.0, 0.01, 0.3924, 0.0, 0.0), 0.03, 1e-12);
  // A change of swing rate counts with l: l dth' = 0.3924 m/s is the same as dv.
  EXPECT_NEAR(theta_bias_from_window(p, 2.0, 0.01, 0.0, 0.3924 / p.rope_length_m, 0.0), 0.03,
              1e-12);
  // Rope damping: Cp / (mp l) dth, mp = 1 kg: Cp = l, dth = 0.3924 rad gives the same again.
  CraneParams damped = p;
  damped.payload_mass_kg = 1.0;
  damped.rope_damping_nms_per_rad = p.rope_length_m;
  EXPECT_NEAR(theta_bias_from_window(damped, 2.0, 0.01, 0.0, 0.0, 0.3924), 0.03, 1e-12);
}

TEST(ThetaBias, FreeSwingAboutAnOffsetIsTheOffset) {
  // th = b + A sin(pi t), th' = A pi cos(pi t) + c (an estimator's rate bias c), cart at rest:
  // after one window the estimate is b and the rate bias c, whatever the swing's phase.
  const CraneParams p = two_second_pendulum();
  const double b = 0.0087, a = 0.02, c = -0.0035, dt = 0.001;
  ThetaBiasEstimator e(p, dt, 2.0, 0.035);
  for (int k = 1; k <= 1999; ++k) {
    const double t = k * dt + 0.3;
    e.update(0.0, b + a * std::sin(std::numbers::pi * t),
             a * std::numbers::pi * std::cos(std::numbers::pi * t) + c);
    ASSERT_EQ(e.bias_rad(), 0.0) << k;  // no full window yet
  }
  for (int k = 2000; k <= 5000; ++k) {
    const double t = k * dt + 0.3;
    e.update(0.0, b + a * std::sin(std::numbers::pi * t),
             a * std::numbers::pi * std::cos(std::numbers::pi * t) + c);
    if (k > 2000) {
      ASSERT_NEAR(e.bias_rad(), b, 1e-6) << k;
      ASSERT_NEAR(e.rate_bias_rad_s(), c, 1e-5) << k;
    }
  }
  // Limited to the mounting tolerance.
  ThetaBiasEstimator small(p, dt, 2.0, 0.005);
  for (int k = 0; k < 2100; ++k) small.update(0.0, b, 0.0);
  EXPECT_DOUBLE_EQ(small.bias_rad(), 0.005);
  // Unless the load has hung quietly about its mean (here: exactly at it) for a whole window
  // (2 s after the first full one): then that mean is the bias, whatever its size.
  ThetaBiasEstimator quiet(p, dt, 2.0, 0.005, 0.01);
  for (int k = 1; k <= 3999; ++k) {
    quiet.update(0.0, b, 0.0);
    if (k > 2000) {
      ASSERT_DOUBLE_EQ(quiet.bias_rad(), 0.005) << k;
    }
  }
  quiet.update(0.0, b, 0.0);
  EXPECT_TRUE(quiet.quiet());
  EXPECT_NEAR(quiet.bias_rad(), b, 1e-12);
}

TEST(ThetaBias, BrakingCartWithTheLoadAtItsSteadyAngle) {
  // The cart brakes at a = 0.5 m/s^2: the load hangs steadily at a / g forward; the reading adds
  // b. The mean reading is b + a / g, but dv = -a T says the true mean is a / g: the estimate is b.
  const CraneParams p = two_second_pendulum();
  const double a = 0.5, b = -0.004, dt = 0.001;
  ThetaBiasEstimator e(p, dt, 2.0, 0.035);
  for (int k = 0; k < 3000; ++k) e.update(2.0 - a * k * dt, b + a / p.gravity_mps2, 0.0);
  EXPECT_NEAR(e.bias_rad(), b, 1e-9);
}

TEST(ThetaBias, AntiswayDoesNotPlanAgainstAConstantReading) {
  // The paper crane at rest, the inclinometer reading 0.5 deg. Without the estimate the stopping
  // plan drives the cart to "catch" a load it believes is displaced; with it, once a pendulum
  // period (2.46 s, 103 MPC periods) has been seen, the plan is the one for a load at rest: 0 N.
  SchemeConfig c;
  c.kind = SchemeKind::kAntisway;
  c.pid.output_min = c.mpc.limits.force_min_n;
  c.pid.output_max = c.mpc.limits.force_max_n;
  SchemeConfig off = c;
  off.antisway.estimate_theta_bias = false;
  auto with = make_scheme(c);
  auto without = make_scheme(off);
  with->reset(State::Zero());
  without->reset(State::Zero());
  const State x(0.0, 0.0, 0.5 * std::numbers::pi / 180.0, 0.0);
  MpcPlan pw, po;
  for (int k = 0; k < 150; ++k) {
    ASSERT_EQ(with->plan(x, 0.0, pw), SolveStatus::kOptimal);
    ASSERT_EQ(without->plan(x, 0.0, po), SolveStatus::kOptimal);
  }
  EXPECT_GT(std::abs(po.force_n), 1.0);
  EXPECT_NEAR(pw.force_n, 0.0, 1e-6);
  EXPECT_NEAR(pw.cart_velocity_next_mps, 0.0, 1e-9);
}

}  // namespace
