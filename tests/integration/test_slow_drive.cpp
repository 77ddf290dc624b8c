// The daemon's logic against crane-sim in lockstep with a drive whose CiA 402 state machine
// follows each controlword 300 ms after it arrived (DriveSettings::answer_delay_s), and with one
// that never follows it (never_answers). Found on the real bus: the sequencing counted ticks, so a
// fault reset was given up after 39 ms under load and a slow drive was declared "did not disable"
// while it was still following the controlword.
// Independent truth: CiA 402's power drive system (Switch on disabled -> Ready to switch on ->
// Switched on -> Operation enabled, one transition per command, each 300 ms late here; disable
// voltage -> Switch on disabled), the drive's statuswords by the state table (0x0250 = Switch on
// disabled with voltage enabled and remote), and the configured timeouts in seconds.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "daemon/app/event_log.hpp"
#include "daemon/core/supervisor.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "tests/common/paper_at_cycle.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

namespace cia402 = drivers::cia402;
using core::EventKind;
using core::StopPhase;
using core::SupervisorState;

constexpr double kAnswerDelayS = 0.3;

// The paper's crane at `cycle_s` and its button timeline (forward from 1 s), no disturbance, and
// a controlled stop requested at 3 s while the cart cruises at 1 m/s (test_daemon_lockstep's
// stop).
crane_sim::LockstepOptions short_run(double cycle_s) {
  const double base_s = scenario::paper_scenario().controller.scheme.pid.period_s;
  const scenario::ScenarioFile f = test::paper_scenario_at_cycle(cycle_s);
  crane_sim::LockstepOptions o;
  o.controller = f.controller;
  o.scheme = control::SchemeKind::kMpcPid;
  o.sim.period_s = cycle_s;
  o.sim.sensors = sim::at_sample_period(o.sim.sensors, base_s, cycle_s);
  o.sim.disturbances.clear();
  o.can.sync_period_s = cycle_s;
  o.stop_at_s = 3.0;
  o.duration_s = 15.0;
  return o;
}

// The first event entering `to` (a stop phase when `phase` is given), if any.
const core::CoreEvent* first_event(const crane_sim::LockstepResult& r, SupervisorState to,
                                   std::optional<StopPhase> phase = std::nullopt) {
  for (const core::CoreEvent& e : r.events) {
    if (e.kind != EventKind::kStateChange && e.kind != EventKind::kFault) continue;
    if (e.to != static_cast<std::uint8_t>(to)) continue;
    if (phase ? (e.from == e.to && e.code == static_cast<std::uint32_t>(*phase)) : e.from != e.to) {
      return &e;
    }
  }
  return nullptr;
}

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

class SlowDrive : public ::testing::TestWithParam<int> {};

// 300 ms late: enabled after the three transitions (each 300 ms plus the SYNC round trip of at
// most two cycles), the press moves the cart, the stop ends at rest, and the disable waits the
// 300 ms the drive takes to show Switch on disabled: stopped, no fault.
TEST_P(SlowDrive, AnswersThreeHundredMillisecondsLateAndStillEnablesStopsAndDisables) {
  const double cycle_s = GetParam() * 1e-3;
  crane_sim::LockstepOptions o = short_run(cycle_s);
  o.sim.drive.answer_delay_s = kAnswerDelayS;
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  ASSERT_TRUE(r.ready_at_s.has_value());
  std::printf("cycle %d ms: ready at %.3f s\n", GetParam(), *r.ready_at_s);
  EXPECT_GE(*r.ready_at_s, 3 * kAnswerDelayS);
  EXPECT_LE(*r.ready_at_s, 3 * (kAnswerDelayS + 2 * cycle_s) + 1e-9);
  EXPECT_TRUE(first_event(r, SupervisorState::kOperating) != nullptr);

  const core::CoreEvent* disabling =
      first_event(r, SupervisorState::kStopping, StopPhase::kDisabling);
  const core::CoreEvent* stopped = first_event(r, SupervisorState::kStopped);
  ASSERT_TRUE(disabling != nullptr);
  ASSERT_TRUE(stopped != nullptr);
  EXPECT_STREQ(stopped->reason, "drive disabled at rest");
  const double disable_s = seconds(stopped->time_ns - disabling->time_ns);
  std::printf("cycle %d ms: disabled %.3f s after disable voltage, stopped at %.3f s\n", GetParam(),
              disable_s, r.sim_time_at(stopped->time_ns));
  EXPECT_GE(disable_s, kAnswerDelayS);
  EXPECT_LE(disable_s, kAnswerDelayS + 2 * cycle_s + 1e-9);
  EXPECT_EQ(first_event(r, SupervisorState::kFault), nullptr);
  EXPECT_EQ(r.final_state, SupervisorState::kStopped);
  EXPECT_EQ(cia402::decode_state(r.final_statusword), cia402::State::kSwitchOnDisabled);
  // Every event of the run is a normal one: none is logged above info.
  for (const core::CoreEvent& e : r.events) {
    const app::EventLine line = app::describe_event(e, r.tick0_ns);
    if (e.kind == EventKind::kStateChange || e.kind == EventKind::kStopRequest) {
      EXPECT_EQ(line.severity, app::EventSeverity::kInfo) << line.text;
    }
  }
}

// The same drive in Fault at start (an EMCY before commissioning): one fault-reset edge, held
// high until the statusword leaves Fault (300 ms and the SYNC round trip), then the three
// transitions. Counting ticks, the last of three resets ended 303 ticks after the first: at 1 ms
// just when a drive 300 ms late answers.
TEST_P(SlowDrive, ALateDriveInFaultAtStartIsResetOnceAndEnabled) {
  const double cycle_s = GetParam() * 1e-3;
  crane_sim::LockstepOptions o = short_run(cycle_s);
  o.sim.drive.answer_delay_s = kAnswerDelayS;
  o.stop_at_s.reset();
  o.duration_s = 2.0;
  o.before_commissioning = [](crane_sim::CraneSim& sim) { sim.drive().raise_fault(0x2310, 0x02); };
  std::vector<std::pair<double, std::uint16_t>> controlwords;
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& sender, double t) {
    if (sender == "daemon" && f.id == 0x201 && f.len >= 2) {
      controlwords.emplace_back(t, static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8)));
    }
  };
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  ASSERT_TRUE(r.ready_at_s.has_value()) << core::to_string(r.final_state);
  std::printf("cycle %d ms: reset and ready at %.3f s\n", GetParam(), *r.ready_at_s);
  EXPECT_GE(*r.ready_at_s, 4 * kAnswerDelayS);
  EXPECT_LE(*r.ready_at_s, 4 * (kAnswerDelayS + 2 * cycle_s) + 0.01 + 1e-9);
  int edges = 0;
  double high_s = 0.0;
  std::uint16_t previous = 0;
  for (const auto& [t, cw] : controlwords) {
    if ((cw & 0x80) && !(previous & 0x80)) ++edges;
    if (cw & 0x80) high_s += cycle_s;
    previous = cw;
  }
  EXPECT_EQ(edges, 1);
  std::printf("cycle %d ms: bit 7 high for %.3f s\n", GetParam(), high_s);
  EXPECT_GE(high_s, kAnswerDelayS);  // until the drive, 300 ms late, had left Fault
  EXPECT_EQ(first_event(r, SupervisorState::kFault), nullptr);
  EXPECT_EQ(r.final_state, SupervisorState::kOperating);  // the button is held from 1 s
}

// A drive that never follows the controlword stays in Switch on disabled: the daemon faults when
// the first step's timeout (enable_step_timeout_s) runs out, naming the state it waited for and
// the statusword it saw; the transitions before it stay info in the log.
TEST_P(SlowDrive, NeverAnswersAndTheDaemonFaultsNamingTheStepAndTheStatusword) {
  const double cycle_s = GetParam() * 1e-3;
  crane_sim::LockstepOptions o = short_run(cycle_s);
  o.sim.drive.never_answers = true;
  o.supervisor.enable.step_timeout_s = 0.5;
  o.duration_s = 1.5;
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_FALSE(r.ready_at_s.has_value());
  EXPECT_EQ(r.final_state, SupervisorState::kFault);
  const core::CoreEvent* fault = first_event(r, SupervisorState::kFault);
  ASSERT_TRUE(fault != nullptr);
  EXPECT_STREQ(fault->reason,
               "drive did not reach 'Ready to switch on' within 0.5 s (last statusword 0x0250 "
               "'Switch on disabled')");
  // The first statusword comes with the answer to the first SYNC: 0.5 s after the tick that
  // reads it, one or two cycles after the loop's first tick.
  const double fault_s = seconds(fault->time_ns - r.tick0_ns);
  std::printf("cycle %d ms: fault %.3f s after the loop's first tick\n", GetParam(), fault_s);
  EXPECT_GE(fault_s, 0.5 + cycle_s - 1e-9);
  EXPECT_LE(fault_s, 0.5 + 2 * cycle_s + 1e-9);
  int supervisor_events = 0;
  for (const core::CoreEvent& e : r.events) {
    if (e.kind != EventKind::kStateChange && e.kind != EventKind::kFault) continue;
    ++supervisor_events;
    const app::EventLine line = app::describe_event(e, r.tick0_ns);
    EXPECT_EQ(line.severity, &e == fault ? app::EventSeverity::kError : app::EventSeverity::kInfo)
        << line.text;
  }
  EXPECT_EQ(supervisor_events, 2);  // start-up -> commissioning, then the fault
}

INSTANTIATE_TEST_SUITE_P(Cycles, SlowDrive, ::testing::Values(1, 10),
                         [](const auto& info) { return std::to_string(info.param) + "ms"; });

}  // namespace
}  // namespace antisway
