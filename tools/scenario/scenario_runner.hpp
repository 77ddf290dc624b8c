#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "control/controller_scheme.hpp"
#include "daemon/ctl/trace_csv.hpp"
#include "tools/scenario/metrics.hpp"
#include "tools/scenario/scenario_config.hpp"

namespace antisway::scenario {

struct RunOptions {
  control::SchemeKind scheme = control::SchemeKind::kMpcPid;
  bool use_estimator = false;  // controller sees the Kalman estimate from simulated sensors
  // The daemon's MPC thread hands its plan to the loop one tick after the snapshot it solved
  // (0: plan and first tick from the same state, the paper's order). With 1 the tick that starts
  // an MPC period still runs on the previous plan and the new one serves from the next tick on,
  // at its sub-step 1, as antiswayd's loop does: the offline run to compare a threaded daemon with.
  int plan_handover_ticks = 0;
  // Called with the state and reference handed to every scheme.plan() (what the controller saw:
  // the Kalman estimate with the estimator on), for tools that study the MPC's inputs
  // (tools/perf/visited_states.hpp) without a second copy of this loop.
  std::function<void(const control::State& x, double reference_mps)> on_plan = nullptr;
  // With a hoist (plant.hoist): the scheme is told the measured rope before every plan and tick
  // (observe_rope_length_for_plan/_for_tick); false keeps it on the configured rope, the
  // baseline of a controller that does not follow the hoist (zv-pid with a fixed frequency).
  // The estimator's filter follows the measured rope either way.
  bool follow_rope = true;
};

// The hoist's side of a trace row (with a hoist only).
struct HoistRow {
  double rope_length_m = 0.0;
  double rope_speed_mps = 0.0;  // > 0 pays out (lowers)
  double reference_mps = 0.0;   // the hoist reference from the up/down presses
};

struct RunResult {
  std::vector<ctl::TraceRow> trace;
  std::vector<HoistRow> hoist;   // one per trace row with a hoist, empty without
  std::vector<double> solve_us;  // wall time of every MPC solve (tools may use clocks)
  std::vector<int> solve_iterations;
  int solve_failures = 0;  // solves whose status was not optimal
  Metrics metrics;
  // With the estimator: the rope length control::RopeLengthEstimator found from the simulated
  // sensors by the end of the run (the controller's model as the nominal rope); nullopt if the
  // swing never sufficed. The scheme does not use it yet.
  std::optional<double> rope_length_estimate_m;
};

// Runs the scenario offline: the same controller objects as the daemon, stepped in sequence
// (plan every MPC period, tick every PID period) against the nonlinear crane (with
// plant.hoist, the hoisting crane: ScenarioPlant).
RunResult run_scenario(const ScenarioFile& f, const RunOptions& options);

}  // namespace antisway::scenario
