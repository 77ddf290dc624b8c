#pragma once
// The daemon's control logic (core::RtCycle + core::MpcStage + core::Supervisor) against
// crane-sim on the in-process bus, in lockstep: each tick the daemon drains the TPDOs of the
// previous SYNC, computes and sends RPDO1 + SYNC (+ its heartbeat); crane-sim then commits the
// RPDO, steps the physics once and answers with its TPDOs, which the next tick reads. The MPC
// runs inline (core::InlineMpc): the plan of an MPC period is solved from the snapshot of the
// tick that starts it, as in the offline runner. At start-up the three simulated nodes are
// commissioned by SDO from the daemon's CAN configuration, exactly as antiswayd does.
//
// It lives in tools/crane_sim (library antisway_crane_sim) because it is the one library that
// sees both sides: crane_sim already depends on the daemon core, while the daemon core must not
// depend on the simulator or the scenario tools (antisway_scenario depends on it). Its trace rows
// are the daemon's (ctl::TraceRow), its metric windows scenario::metric_windows of the timeline.
//
// Time: the daemon's clock is simulated (one PID period per tick), crane-sim's physics time is the
// number of SYNCs it has seen; trace rows carry crane-sim's time, the true plant state before the
// step and the force the daemon commanded for it, like crane-scenario's trace.

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "control/controller_scheme.hpp"
#include "daemon/config/can_config.hpp"
#include "daemon/config/controller_config.hpp"
#include "daemon/config/daemon_config.hpp"
#include "daemon/core/core_events.hpp"
#include "daemon/core/rt_cycle.hpp"
#include "daemon/core/supervisor.hpp"
#include "daemon/ctl/trace_csv.hpp"
#include "drivers/can/can_frame.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/devices/commissioning.hpp"
#include "drivers/devices/operator_inputs.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::crane_sim {

class CraneSim;

// What a test may reach into each tick (fault injection on the daemon's side of the bus, the
// operator's fault reset).
struct LockstepHooks {
  core::RtCycle& cycle;
  core::Supervisor& supervisor;
  drivers::InprocBus& bus;
  drivers::InprocBus::Endpoint& daemon_endpoint;
  CraneSim& sim;
  std::uint64_t tick = 0;   // loop ticks so far (crane-sim's time stands still without SYNCs)
  std::int64_t now_ns = 0;  // the daemon's time of the tick about to run
};

struct LockstepOptions {
  SimScenario sim = paper_sim_scenario();
  config::ControllerConfig controller = config::paper_controller_config();
  control::SchemeKind scheme = control::SchemeKind::kMpcPid;
  config::CanConfig can;  // defaults match crane-sim's devices
  core::SupervisorConfig supervisor;
  // The loop's part of the `safety` section (inclinometer reaction, watch, bus recovery).
  config::SafetyConfig safety;
  bool fallback = true;  // the open-loop fallback for a failed inclinometer or MPC, as antiswayd
  core::StateSource state_source = core::StateSource::kKalman;
  double duration_s = 15.0;         // crane-sim time to run for
  double max_loop_s = 60.0;         // beyond duration_s: loop time without SYNCs reaching crane-sim
  std::optional<double> stop_at_s;  // request a controlled stop (as SIGTERM does) at this time
  // Replaces the scheme the daemon runs by a wrapper of it (fault injection in tests).
  std::function<std::unique_ptr<control::ControllerScheme>(
      std::unique_ptr<control::ControllerScheme>)>
      wrap_scheme;
  // The operator's buttons from elsewhere (e.g. drivers::GpioInputs), as antiswayd passes them
  // with buttons.source gpio; null: crane-sim's CiA 401 I/O module. Must outlive the run.
  drivers::OperatorInputs* external_buttons = nullptr;
  // Called once after power-on, before the SDO commissioning (e.g. to change an object).
  std::function<void(CraneSim& sim)> before_commissioning;
  // Called before each tick with crane-sim's time.
  std::function<void(double sim_time_s, LockstepHooks& hooks)> before_tick;
  // A loaded machine's timing: for the tick about to run, how many of crane-sim's frames
  // answering the previous SYNC reach the daemon before the tick reads the bus (-1 or no
  // function: all of them). The rest are read by the next tick, after that tick's own answers
  // have been sent, as when a slow crane-sim's TPDOs straddle the daemon's tick.
  std::function<int(std::uint64_t tick)> answers_in_time;
  // A late loop (an overloaded machine, a stalled RT thread): the periods the tick about to run
  // comes late by (0 or no function: on time). The plant runs on through them (crane-sim's free
  // run: the drive holds its last torque in CST, follows its last target velocity in CSV) and the
  // daemon's clock jumps by them, as antiswayd's timer skips the periods it missed.
  std::function<int(std::uint64_t tick)> late_periods;
  // A stalled MPC thread: the plan solved from the snapshot of loop tick `first_tick` (the
  // daemon's period count) reaches the loop this many periods later (0 or no function: on the
  // tick it was solved for, as the inline MPC does).
  std::function<int(std::uint64_t first_tick)> plan_delay_periods;
  // Frames to crane-sim's answers that never reach the daemon (lost on the way), with the loop
  // tick about to read them.
  std::function<bool(const drivers::CanFrame&, std::uint64_t tick)> lose_answer;
  // Frames to crane-sim's answers that the tick about to read them does not see: the next tick
  // reads them first (one device's answers straddling the tick while the others' do not).
  std::function<bool(const drivers::CanFrame&, std::uint64_t tick)> hold_answer;
  // Every frame on the bus, with its sender ("daemon" or "crane-sim") and crane-sim's time.
  std::function<void(const drivers::CanFrame&, const std::string& sender, double sim_time_s)>
      on_frame;
};

struct LockstepResult {
  std::vector<drivers::CommissioningReport> reports;
  bool commissioned = false;
  std::optional<double> ready_at_s;  // crane-sim time when the supervisor reached ready
  std::vector<ctl::TraceRow> trace;
  std::vector<core::CoreEvent> events;
  // The events' reasons, copied (a reason the supervisor composed, with a statusword in it, ends
  // with the run's supervisor): events[i].reason points in here, and copies of the result share
  // it.
  std::shared_ptr<std::deque<std::string>> reason_texts =
      std::make_shared<std::deque<std::string>>();
  core::SupervisorState final_state = core::SupervisorState::kStartUp;
  std::uint16_t final_statusword = 0;  // the drive's statusword as the daemon last saw it
  core::RtCycleCounters counters;
  core::CycleHealth health;
  // crane-sim's time at each loop tick, and the daemon's (tick k ran at tick0_ns + k tick
  // periods unless ticks came late).
  std::vector<double> sim_time_per_tick;
  std::vector<std::int64_t> daemon_time_per_tick;
  // The cart's highest real speed, also between SYNCs (a late loop's free-running periods).
  double peak_cart_speed_mps = 0.0;
  std::int64_t tick0_ns = 0;
  std::int64_t tick_period_ns = 1'000'000;  // the PID (= SYNC) period
  // crane-sim's time when the loop ran at daemon time `ns` (an event's time_ns).
  double sim_time_at(std::int64_t ns) const;
  std::uint64_t mpc_solves = 0, mpc_failures = 0;
};

// Throws std::invalid_argument for inconsistent options (see the parts).
LockstepResult run_lockstep(const LockstepOptions& options);

}  // namespace antisway::crane_sim
