// The four controller schemes: what each turns the operator reference and the plan into.
#include <gtest/gtest.h>

#include <cmath>

#include "control/controller_scheme.hpp"
#include "control/operator_reference.hpp"
#include "tests/common/scheme_fixtures.hpp"

namespace {

using namespace antisway::control;

SchemeConfig paper(SchemeKind kind) { return antisway::test::paper_scheme(kind); }
MpcPlan fake_plan() { return antisway::test::fake_plan(420.0); }

TEST(OperatorReference, EquationSix) {
  EXPECT_EQ(operator_reference(true, false, 1.0), 1.0);
  EXPECT_EQ(operator_reference(false, true, 1.0), -1.0);
  EXPECT_EQ(operator_reference(false, false, 1.0), 0.0);
  EXPECT_EQ(operator_reference(true, true, 1.0), 0.0);
}

TEST(Schemes, NamesRoundTrip) {
  for (SchemeKind k :
       {SchemeKind::kMpc, SchemeKind::kMpcPid, SchemeKind::kZvPid, SchemeKind::kPid}) {
    SchemeKind back;
    ASSERT_TRUE(scheme_from_string(to_string(k), back));
    EXPECT_EQ(back, k);
  }
  SchemeKind k;
  EXPECT_FALSE(scheme_from_string("lqr", k));
}

TEST(Schemes, StandardMpcSendsTheFirstOptimalForceHeld) {
  auto s = make_scheme(paper(SchemeKind::kMpc));
  s->reset(State::Zero());
  const MpcPlan p = fake_plan();
  for (int j = 0; j < 24; ++j) {
    const TickOutput o = s->tick(State(0, 0.1 * j, 0.01, 0), 1.0, p, j);
    EXPECT_DOUBLE_EQ(o.force_n, 420.0);
    EXPECT_DOUBLE_EQ(o.force_ff_n, 420.0);
    EXPECT_TRUE(std::isnan(o.cart_velocity_reference_mps));
  }
}

TEST(Schemes, MpcPidFollowsThePredictedVelocityOncePerPeriod) {
  auto s = make_scheme(paper(SchemeKind::kMpcPid));
  s->reset(State::Zero());
  const MpcPlan p = fake_plan();
  // First tick from rest: e = 0.24, P = 1800 * 0.24 = 432, derivative kick on the error step:
  // Kp Td N / (Td + N Ts) * e = 1800 * 0.0056 * 20 / (0.0056 + 0.02) * 0.24 = 1890; all saturates.
  const TickOutput o = s->tick(State::Zero(), 1.0, p, 0);
  EXPECT_DOUBLE_EQ(o.cart_velocity_reference_mps, 0.24);
  EXPECT_DOUBLE_EQ(o.force_ff_n, 420.0);
  EXPECT_DOUBLE_EQ(o.force_n, 1000.0);
  for (int j = 1; j < 24; ++j) {
    EXPECT_DOUBLE_EQ(s->tick(State::Zero(), 1.0, p, j).cart_velocity_reference_mps, 0.24);
  }
  // Measured velocity at the reference: the feedforward passes, plus what the integral gathered.
  auto s2 = make_scheme(paper(SchemeKind::kMpcPid));
  s2->reset(State(0, 0.24, 0, 0));
  const TickOutput o2 = s2->tick(State(0, 0.24, 0, 0), 1.0, p, 0);
  EXPECT_NEAR(o2.force_n, 420.0, 1e-9);
}

TEST(Schemes, MpcPidPerSubstepFollowsTheModelEveryMillisecond) {
  SchemeConfig c = paper(SchemeKind::kMpcPid);
  c.velocity_reference = VelocityReference::kPerSubstep;
  auto s = make_scheme(c);
  s->reset(State::Zero());
  const MpcPlan p = fake_plan();
  for (int j = 0; j < 24; ++j) {
    EXPECT_DOUBLE_EQ(s->tick(State::Zero(), 1.0, p, j).cart_velocity_reference_mps, 0.01 * (j + 1));
  }
  // A plan older than its period holds its last sub-step.
  EXPECT_DOUBLE_EQ(s->tick(State::Zero(), 1.0, p, 30).cart_velocity_reference_mps, 0.24);
}

TEST(Schemes, FrictionFeedforwardPushesInTheDirectionOfTheReference) {
  SchemeConfig c = paper(SchemeKind::kMpcPid);
  c.friction_feedforward_n = 150.0;
  c.friction_feedforward_band_mps = 0.01;
  auto s = make_scheme(c);
  s->reset(State(0, 0.24, 0, 0));
  // v_ref = 0.24 m/s is far outside the band: the full 150 N adds to u_bar_1 = 420 N.
  const TickOutput o = s->tick(State(0, 0.24, 0, 0), 1.0, fake_plan(), 0);
  EXPECT_DOUBLE_EQ(o.force_ff_n, 570.0);
  EXPECT_NEAR(o.force_n, 570.0, 1e-9);
  // Inside the band it is proportional: v_ref = 0.005 m/s gives half of it, backwards negative.
  MpcPlan p = fake_plan();
  p.cart_velocity_next_mps = -0.005;
  p.force_n = 0.0;
  auto s2 = make_scheme(c);
  s2->reset(State(0, -0.005, 0, 0));
  EXPECT_NEAR(s2->tick(State(0, -0.005, 0, 0), 0.0, p, 0).force_ff_n, -75.0, 1e-9);
}

TEST(Schemes, PidFollowsTheButtonStep) {
  auto s = make_scheme(paper(SchemeKind::kPid));
  s->reset(State::Zero());
  const TickOutput o = s->tick(State::Zero(), 1.0, MpcPlan{}, 0);
  EXPECT_DOUBLE_EQ(o.cart_velocity_reference_mps, 1.0);
  EXPECT_DOUBLE_EQ(o.force_n, 1000.0);  // saturated
  EXPECT_DOUBLE_EQ(o.force_ff_n, 0.0);
  EXPECT_FALSE(s->uses_mpc());
}

TEST(Schemes, ZvPidShapesTheStepIntoTwoImpulses) {
  auto s = make_scheme(paper(SchemeKind::kZvPid));
  s->reset(State::Zero());
  // Table I: wn = sqrt(9.81/1.5), zeta = Cp / (2 mp l^2 wn); K = exp(-zeta pi / sqrt(1 - zeta^2)).
  const double wn = std::sqrt(9.81 / 1.5);
  const double zeta = 0.1 / (2 * 10.0 * 1.5 * 1.5 * wn);
  const double k = std::exp(-zeta * M_PI / std::sqrt(1 - zeta * zeta));
  const double a1 = 1.0 / (1.0 + k);
  const int delay = static_cast<int>(std::lround(M_PI / (wn * std::sqrt(1 - zeta * zeta)) / 0.001));
  for (int j = 0; j < delay; ++j) {
    ASSERT_NEAR(s->tick(State::Zero(), 1.0, MpcPlan{}, 0).cart_velocity_reference_mps, a1, 1e-12)
        << j;
  }
  EXPECT_NEAR(s->tick(State::Zero(), 1.0, MpcPlan{}, 0).cart_velocity_reference_mps, 1.0, 1e-12);
}

TEST(Schemes, RejectsAnMpcPeriodThatIsNotAMultipleOfThePidPeriod) {
  SchemeConfig c = paper(SchemeKind::kMpcPid);
  c.mpc.period_s = 0.0245;
  EXPECT_THROW(make_scheme(c), std::invalid_argument);
}

}  // namespace
