// The 1 kHz pieces and the whole offline scenario. The scenario benchmark reports how many times
// faster than real time the 15 s section V run goes (counter "x_realtime").
#include <benchmark/benchmark.h>

#include <string>

#include "control/controller_scheme.hpp"
#include "control/pid.hpp"
#include "control/state_estimator.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace {

using namespace antisway;

void BM_PidStep(benchmark::State& state) {
  control::Pid pid(control::PidConfig{});
  pid.reset(0.0, 0.0);
  double v = 0.0;
  for (auto _ : state) {
    const double u = pid.update(0.5, v, 100.0);
    v += 1e-6 * u;  // a crude plant, so that the inputs change every step
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_PidStep);

// Arg 0: max_theta_age_steps (0: the filter before the ages, its history only the
// inclinometer's 10 periods; 2: the default); arg 1: the ages the readings are given (periods).
void BM_EstimatorStep(benchmark::State& state) {
  control::EstimatorConfig c;
  c.theta_delay_steps = 10;
  c.max_theta_age_steps = static_cast<int>(state.range(0));
  const int age = static_cast<int>(state.range(1));
  control::StateEstimator est(c);
  est.reset(control::State::Zero());
  double t = 0.0;
  for (auto _ : state) {
    est.predict(100.0);
    est.correct(0.01 * t, 0.01, 1e-3, true, age);
    t += 1e-3;
    benchmark::DoNotOptimize(est.state());
  }
}
BENCHMARK(BM_EstimatorStep)->Args({0, 0})->Args({2, 0})->Args({2, 1})->Args({4, 1});

// What the ages cost at construction (A + 2 Riccati solves for A, 2 without ages), which the
// retuner pays on the MPC thread. Args: max_theta_age_steps, theta_delay_steps.
void BM_EstimatorConstruction(benchmark::State& state) {
  control::EstimatorConfig c;
  c.theta_delay_steps = static_cast<int>(state.range(1));
  c.max_theta_age_steps = static_cast<int>(state.range(0));
  for (auto _ : state) {
    control::StateEstimator est(c);
    benchmark::DoNotOptimize(&est);
  }
  state.SetLabel("max age " + std::to_string(state.range(0)) + ", delay " +
                 std::to_string(state.range(1)));
}
BENCHMARK(BM_EstimatorConstruction)
    ->Args({0, 10})
    ->Args({2, 10})
    ->Args({4, 10})
    ->Args({0, 40})
    ->Args({2, 40})
    ->Unit(benchmark::kMillisecond);

void BM_MpcPidTick(benchmark::State& state) {
  control::SchemeConfig c;
  auto scheme = control::make_scheme(c);
  control::MpcPlan plan;
  scheme->plan(control::State::Zero(), 1.0, plan);
  int k = 0;
  for (auto _ : state) {
    const auto out = scheme->tick(control::State(0, 0.1, 0.01, 0), 1.0, plan, k++ % 24);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_MpcPidTick);

void scenario(benchmark::State& state, control::SchemeKind kind, control::QpSolverKind solver,
              bool estimator) {
  scenario::ScenarioFile f = scenario::paper_scenario();
  f.controller.scheme.mpc.solver = solver;
  for (auto _ : state) {
    const auto r = scenario::run_scenario(f, scenario::RunOptions{kind, estimator});
    benchmark::DoNotOptimize(r.metrics.residual_sway_deg);
  }
  state.counters["x_realtime"] = benchmark::Counter(
      f.scenario.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Scenario_MpcPid_ActiveSet(benchmark::State& s) {
  scenario(s, control::SchemeKind::kMpcPid, control::QpSolverKind::kActiveSet, false);
}
void BM_Scenario_MpcPid_ActiveSet_Estimator(benchmark::State& s) {
  scenario(s, control::SchemeKind::kMpcPid, control::QpSolverKind::kActiveSet, true);
}
void BM_Scenario_Mpc_ActiveSet(benchmark::State& s) {
  scenario(s, control::SchemeKind::kMpc, control::QpSolverKind::kActiveSet, false);
}
void BM_Scenario_MpcPid_Ipopt(benchmark::State& s) {
  scenario(s, control::SchemeKind::kMpcPid, control::QpSolverKind::kIpopt, false);
}
void BM_Scenario_ZvPid(benchmark::State& s) {
  scenario(s, control::SchemeKind::kZvPid, control::QpSolverKind::kActiveSet, false);
}
BENCHMARK(BM_Scenario_MpcPid_ActiveSet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scenario_MpcPid_ActiveSet_Estimator)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scenario_Mpc_ActiveSet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scenario_ZvPid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scenario_MpcPid_Ipopt)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
