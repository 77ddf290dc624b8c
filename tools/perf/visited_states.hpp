#pragma once
// The MPC inputs a scenario run really produces: the state and reference handed to every
// scheme.plan() call. tools/scenario/run_scenario() keeps only the true plant state in its trace,
// not what the controller saw (the Kalman estimate when the estimator is on), so this runs that
// very loop (RunOptions::on_plan) and records the plan inputs.

#include <vector>

#include "control/controller_scheme.hpp"
#include "tools/scenario/scenario_config.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway::perf {

struct MpcInput {
  control::State x;
  double reference_mps = 0.0;
};

inline std::vector<MpcInput> visited_mpc_inputs(const scenario::ScenarioFile& f,
                                                control::SchemeKind kind, bool use_estimator) {
  std::vector<MpcInput> inputs;
  scenario::RunOptions options;
  options.scheme = kind;
  options.use_estimator = use_estimator;
  options.on_plan = [&](const control::State& x, double w) { inputs.push_back({x, w}); };
  scenario::run_scenario(f, options);
  return inputs;
}

}  // namespace antisway::perf
