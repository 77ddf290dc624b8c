// MpcStage's hand-over: a plan solved on the MPC thread first serves the tick after its snapshot,
// so it is planned from the state one PID period ahead. The expected states are the cart's
// equations of motion over 1 ms by hand (small enough that the first-order terms decide).

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "daemon/core/mpc_stage.hpp"
#include "tests/common/scheme_fixtures.hpp"

namespace antisway::core {
namespace {

// Records the state and reference every plan() was asked for.
class RecordingScheme final : public control::ControllerScheme {
 public:
  control::SchemeKind kind() const override { return control::SchemeKind::kMpcPid; }
  bool uses_mpc() const override { return true; }
  control::SolveStatus plan(const control::State& x, double reference_mps,
                            control::MpcPlan& out) override {
    planned_from = x;
    planned_reference_mps = reference_mps;
    out = test::fake_plan(100.0);
    return control::SolveStatus::kOptimal;
  }
  control::TickOutput tick(const control::State&, double, const control::MpcPlan&, int) override {
    return {};
  }
  void reset(const control::State&) override {}

  control::State planned_from = control::State::Constant(-1.0);
  double planned_reference_mps = -1.0;
};

// The paper's model (Table I): m_C 38 kg, m_p 10 kg, l 1.5 m, C_C 20 Ns/m.
PlanHandover next_tick() { return PlanHandover{1, control::CraneParams{}, 0.001}; }

// The previous tick's force: `ff_n` of it the plan's feedforward, the rest the velocity loop's.
StateSnapshot snapshot(double v_mps, double ff_n, double disturbance_n, double feedback_n = 0.0) {
  StateSnapshot s;
  s.tick = 240;
  s.estimate_valid = true;
  s.state = {2.0, v_mps, 0.0, 0.0};
  s.reference_mps = 1.0;
  s.force_n = ff_n + feedback_n;
  s.force_ff_n = ff_n;
  s.force_disturbance_n = disturbance_n;
  return s;
}

TEST(MpcStage, InlinePlansFromTheSnapshotForItsOwnTick) {
  RecordingScheme scheme;
  MpcStage stage(scheme);
  const PlanMessage m = stage.run(snapshot(0.5, 300.0, 50.0));
  EXPECT_EQ(m.first_tick, 240u);
  EXPECT_TRUE(m.usable);
  EXPECT_EQ(scheme.planned_from, control::State(2.0, 0.5, 0.0, 0.0));
  EXPECT_EQ(scheme.planned_reference_mps, 1.0);
}

TEST(MpcStage, NextTickHandOverPlansFromTheStateOnePeriodAhead) {
  RecordingScheme scheme;
  MpcStage stage(scheme, next_tick());
  // At rest with theta = 0 the cart accelerates at F / m_C = 380 / 38 = 10 m/s^2 and the rope
  // angle at -F / (m_C l) = -6.67 rad/s^2: after 1 ms, 10 mm/s and -6.67 mrad/s.
  const PlanMessage m = stage.run(snapshot(0.0, 380.0, 0.0));
  EXPECT_EQ(m.first_tick, 241u);
  EXPECT_NEAR(scheme.planned_from[1], 0.010, 1e-5);
  EXPECT_NEAR(scheme.planned_from[3], -0.010 / 1.5, 1e-5);
  EXPECT_NEAR(scheme.planned_from[0], 2.0 + 0.5 * 10.0 * 1e-6, 1e-8);
  EXPECT_EQ(scheme.planned_reference_mps, 1.0);
}

// The plan is for the nominal model: only the plan's own force carries the state on, not the
// velocity loop's correction nor the estimated unmodelled force (which jumps when the drive's
// frames straddle a tick).
TEST(MpcStage, OnlyThePlansForceCarriesTheStateOn) {
  RecordingScheme plain, corrected;
  MpcStage a(plain, next_tick());
  MpcStage b(corrected, next_tick());
  a.run(snapshot(0.0, 380.0, 0.0));
  b.run(snapshot(0.0, 380.0, 500.0, -200.0));
  EXPECT_NEAR(corrected.planned_from[1], 0.010, 1e-5);
  EXPECT_NEAR((corrected.planned_from - plain.planned_from).norm(), 0.0, 1e-12);
}

TEST(MpcStage, CruisingAgainstViscousFrictionTheCartMovesOnAtItsSpeed) {
  RecordingScheme scheme;
  MpcStage stage(scheme, next_tick());
  // 0.5 m/s against C_C = 20 Ns/m takes 10 N: the speed holds, the cart travels 0.5 mm.
  stage.run(snapshot(0.5, 10.0, 0.0));
  EXPECT_NEAR(scheme.planned_from[0], 2.0005, 1e-9);
  EXPECT_NEAR(scheme.planned_from[1], 0.5, 1e-7);
  EXPECT_NEAR(scheme.planned_from[2], 0.0, 1e-9);
}

TEST(MpcStage, ANonFiniteForceInTheSnapshotDoesNotReachThePlan) {
  RecordingScheme scheme;
  MpcStage stage(scheme, next_tick());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const PlanMessage m = stage.run(snapshot(0.5, nan, nan));
  EXPECT_TRUE(scheme.planned_from.allFinite());
  EXPECT_TRUE(m.usable);
}

TEST(MpcStage, RefusesANegativeHandOverOrAZeroPeriod) {
  RecordingScheme scheme;
  EXPECT_THROW(MpcStage(scheme, PlanHandover{-1, control::CraneParams{}, 0.001}),
               std::invalid_argument);
  EXPECT_THROW(MpcStage(scheme, PlanHandover{1, control::CraneParams{}, 0.0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace antisway::core
