// The bring-up jog against crane-sim in lockstep (in-process bus, SDO commissioning as antiswayd):
// the daemon's signs configured right and wrong. Independent truth: crane-sim's own plant trace
// (which way the cart really went, how far), and the physics of the verdict (the payload lags
// behind the real motion). A wrong drive.scaling.invert_direction is the daemon reading and
// commanding the drive mirrored; a wrong inclinometer.invert_sign the daemon reading the angle
// mirrored; crane-sim stays as it is.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>

#include "daemon/core/jog_report.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"

namespace antisway {
namespace {

using core::SupervisorState;

constexpr double kJogAtS = 2.0;  // the crane is ready and at rest by then

struct JogRun {
  crane_sim::LockstepResult result;
  core::JogReport report;
  double true_travel_m = 0.0;        // crane-sim's cart, from the jog's start to its end
  double true_peak_speed_mps = 0.0;  // over the jog
  double true_travel_after_m = 0.0;  // from the jog's end to the end of the run
  bool jogged = false;
};

JogRun run_jog(drivers::cia402::Mode mode, bool invert_direction, bool invert_sign,
               double speed_mps = 0.05, double distance_m = 0.05) {
  crane_sim::LockstepOptions o;
  o.sim.buttons.clear();
  o.sim.disturbances.clear();
  o.duration_s = 7.0;
  o.can.drive.mode = mode;
  o.can.drive.scaling.invert_direction = invert_direction;
  o.can.inclinometer.invert_sign = invert_sign;
  JogRun run;
  o.before_tick = [&](double t, crane_sim::LockstepHooks& h) {
    if (!run.jogged && t >= kJogAtS) {
      EXPECT_EQ(h.supervisor.state(), SupervisorState::kReady);
      h.cycle.request_jog({1, speed_mps, distance_m});
      run.jogged = true;
    }
  };
  run.result = crane_sim::run_lockstep(o);
  run.report = run.result.health.jog;
  std::optional<double> start_x, end_x;
  const double end_s = kJogAtS + run.report.elapsed_s;
  for (const ctl::TraceRow& row : run.result.trace) {
    if (row.t_s < kJogAtS) continue;
    if (!start_x) start_x = row.cart_pos_m;
    if (row.t_s <= end_s) {
      run.true_travel_m = row.cart_pos_m - *start_x;
      run.true_peak_speed_mps = std::max(run.true_peak_speed_mps, std::abs(row.cart_vel_mps));
    } else {
      if (!end_x) end_x = row.cart_pos_m;
      run.true_travel_after_m =
          std::max(run.true_travel_after_m, std::abs(row.cart_pos_m - *end_x));
    }
  }
  std::printf(
      "jog %s dir %d sign %d: %s (%s), true travel %+.4f m, encoder %+.4f m, peak %.3f "
      "m/s, sway corr %+.2f peak %.2f deg (model %.2f), final %s\n",
      mode == drivers::cia402::Mode::kCyclicSynchronousVelocity ? "csv" : "cst", invert_direction,
      invert_sign, core::to_string(run.report.phase), run.report.reason, run.true_travel_m,
      run.report.travel_m, run.true_peak_speed_mps, run.report.sway_correlation,
      run.report.sway_peak_rad * 57.29578, run.report.expected_sway_rad * 57.29578,
      core::to_string(run.result.final_state));
  return run;
}

// The operator's answer, as crane-sim's cart really went.
bool moved_as_told(const JogRun& r, double speed_mps = 0.05) {
  return r.true_travel_m * speed_mps > 0.0;
}

class JogLockstep : public ::testing::TestWithParam<drivers::cia402::Mode> {};

TEST_P(JogLockstep, RightSignsAreConfirmedAndTheCraneIsReadyAgain) {
  const JogRun r = run_jog(GetParam(), false, false);
  ASSERT_TRUE(r.jogged);
  EXPECT_EQ(r.report.phase, core::JogPhase::kDone) << r.report.reason;
  EXPECT_NEAR(r.true_travel_m, 0.05, 0.01);
  EXPECT_LT(r.true_peak_speed_mps, 0.05 * 1.3);
  EXPECT_NEAR(r.report.travel_m, r.true_travel_m, 0.002);
  EXPECT_GT(r.report.sway_correlation, 0.8);
  const core::JogVerdict v = core::jog_verdict(r.report, moved_as_told(r));
  EXPECT_EQ(v.encoder, core::EncoderFinding::kAgrees);
  EXPECT_EQ(v.change_invert_direction, false);
  EXPECT_EQ(v.change_invert_sign, false);
  // Back in ready: the run ended by its duration, the scheme holding the cart and damping the
  // jog's swing (a few centimetres of cart motion).
  EXPECT_EQ(r.result.final_state, SupervisorState::kReady);
  EXPECT_FALSE(r.report.drive_disabled);
}

// One sign wrong: the scheme would push the swing (it read as swinging ahead of the command), so
// the jog ends with the drive's quick stop and the drive disabled; the cart then stays put.
void expect_stopped_after(const JogRun& r) {
  EXPECT_TRUE(r.report.drive_disabled) << r.report.reason;
  EXPECT_EQ(r.result.final_state, SupervisorState::kStopped);
  EXPECT_LT(r.true_travel_after_m, 0.005);
}

TEST_P(JogLockstep, WrongInvertDirectionMovesTheCartBackwardAndTheVerdictNamesIt) {
  const JogRun r = run_jog(GetParam(), true, false);
  EXPECT_EQ(r.report.phase, core::JogPhase::kDone) << r.report.reason;
  EXPECT_NEAR(r.true_travel_m, -0.05, 0.01);  // mirrored: the other way, but no further
  EXPECT_GT(r.report.travel_m, 0.0);          // the encoder agrees with the mirrored command
  EXPECT_LT(r.report.sway_correlation, -0.8);
  ASSERT_FALSE(moved_as_told(r));
  const core::JogVerdict v = core::jog_verdict(r.report, false);
  EXPECT_EQ(v.change_invert_direction, true);
  EXPECT_EQ(v.change_invert_sign, false);
  expect_stopped_after(r);
}

TEST_P(JogLockstep, WrongInvertSignIsNamed) {
  const JogRun r = run_jog(GetParam(), false, true);
  EXPECT_EQ(r.report.phase, core::JogPhase::kDone) << r.report.reason;
  EXPECT_NEAR(r.true_travel_m, 0.05, 0.01);
  EXPECT_LT(r.report.sway_correlation, -0.8);
  const core::JogVerdict v = core::jog_verdict(r.report, moved_as_told(r));
  EXPECT_EQ(v.change_invert_direction, false);
  EXPECT_EQ(v.change_invert_sign, true);
  expect_stopped_after(r);
}

TEST_P(JogLockstep, BothWrongAndABackwardJog) {
  const JogRun r = run_jog(GetParam(), true, true, -0.08, 0.1);
  EXPECT_EQ(r.report.phase, core::JogPhase::kDone) << r.report.reason;
  EXPECT_NEAR(r.true_travel_m, 0.1, 0.01);  // a backward jog, mirrored
  const core::JogVerdict v = core::jog_verdict(r.report, moved_as_told(r, -0.08));
  EXPECT_EQ(v.change_invert_direction, true);
  EXPECT_EQ(v.change_invert_sign, true);
  // Both wrong is a mirrored crane: the loop is consistent (the buttons drive the wrong way,
  // which the operator sees), so the daemon is back in ready.
  EXPECT_EQ(r.result.final_state, SupervisorState::kReady);
}

INSTANTIATE_TEST_SUITE_P(DriveModes, JogLockstep,
                         ::testing::Values(drivers::cia402::Mode::kCyclicSynchronousTorque,
                                           drivers::cia402::Mode::kCyclicSynchronousVelocity),
                         [](const auto& info) {
                           return info.param == drivers::cia402::Mode::kCyclicSynchronousTorque
                                      ? std::string("Torque")
                                      : std::string("Velocity");
                         });

TEST(JogLockstepRefusal, ATooFastJogIsRefusedAndNothingMoves) {
  crane_sim::LockstepOptions o;
  o.sim.buttons.clear();
  o.sim.disturbances.clear();
  o.duration_s = 3.0;
  bool asked = false;
  o.before_tick = [&](double t, crane_sim::LockstepHooks& h) {
    if (!asked && t >= kJogAtS) {
      h.cycle.request_jog({7, 0.5, 0.05});
      asked = true;
    }
  };
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  EXPECT_EQ(r.health.jog.id, 7u);
  EXPECT_EQ(r.health.jog.phase, core::JogPhase::kRefused);
  double peak = 0.0;
  for (const ctl::TraceRow& row : r.trace) peak = std::max(peak, std::abs(row.cart_vel_mps));
  EXPECT_LT(peak, 0.005);
  EXPECT_EQ(r.final_state, SupervisorState::kReady);
}

}  // namespace
}  // namespace antisway
