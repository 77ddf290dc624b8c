// MPC costs on states of a closed-loop run of the linear model (section V's reference profile:
// button pressed 1-6 s, +500 N on the cart from 9 s, 15 s), visited in order so that the warm
// starts see what they would see in the loop.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "control/active_set_qp_solver.hpp"
#include "control/ipopt_qp_solver.hpp"
#include "control/mpc.hpp"
#include "control/mpc_condenser.hpp"

namespace antisway::control {
namespace {

struct Sample {
  State x;
  double reference_mps;
};

const std::vector<Sample>& closed_loop_states() {
  static const std::vector<Sample> samples = [] {
    MpcConfig c;
    Mpc mpc(c);
    const DiscreteModel m = discretize_zoh(continuous_model(c.model), c.period_s);
    std::vector<Sample> out;
    State x = State::Zero();
    for (int k = 0; k * c.period_s < 15.0; ++k) {
      const double t = k * c.period_s;
      const double w = (t >= 1.0 && t < 6.0) ? 1.0 : 0.0;
      const double disturbance_n = t >= 9.0 ? 500.0 : 0.0;
      out.push_back({x, w});
      MpcPlan plan;
      mpc.step(x, w, plan);
      x = m.Ad * x + m.Bd * (plan.force_n + disturbance_n);
    }
    return out;
  }();
  return samples;
}

MpcCondenser paper_condenser() {
  const MpcConfig c;
  return MpcCondenser(
      discretize_zoh(continuous_model(c.model), c.period_s),
      OcpSettings{c.prediction_horizon, c.control_horizon, c.weight_sway_rate, c.weight_force},
      c.limits);
}

void BM_Condense(benchmark::State& state) {
  for (auto _ : state) {
    MpcCondenser condenser = paper_condenser();
    benchmark::DoNotOptimize(condenser.structure().H.data());
  }
}
BENCHMARK(BM_Condense);

void BM_QpUpdate(benchmark::State& state) {
  const auto& samples = closed_loop_states();
  const MpcCondenser condenser = paper_condenser();
  Eigen::VectorXd g(5), lbA(30), ubA(30);
  std::size_t i = 0;
  for (auto _ : state) {
    const Sample& s = samples[i];
    condenser.update(s.x, s.reference_mps, g, lbA, ubA);
    benchmark::DoNotOptimize(g.data());
    benchmark::DoNotOptimize(lbA.data());
    benchmark::DoNotOptimize(ubA.data());
    i = (i + 1) % samples.size();
  }
}
BENCHMARK(BM_QpUpdate);

// Precomputed QP data per state, so that the solver benchmarks time the solve alone.
struct QpData {
  Eigen::VectorXd g, lbA, ubA;
};

std::vector<QpData> qp_data(const MpcCondenser& condenser) {
  std::vector<QpData> out;
  for (const Sample& s : closed_loop_states()) {
    QpData d{Eigen::VectorXd(5), Eigen::VectorXd(30), Eigen::VectorXd(30)};
    condenser.update(s.x, s.reference_mps, d.g, d.lbA, d.ubA);
    out.push_back(d);
  }
  return out;
}

template <typename Solver>
void run_solver(benchmark::State& state, Solver& solver, const std::vector<QpData>& data) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(5);
  std::size_t i = 0;
  int iterations = 0;
  for (auto _ : state) {
    const QpData& d = data[i];
    benchmark::DoNotOptimize(solver.solve(d.g, d.lbA, d.ubA, z, iterations));
    benchmark::DoNotOptimize(z.data());
    i = (i + 1) % data.size();
  }
}

void BM_IpoptSolve(benchmark::State& state) {
  const MpcCondenser condenser = paper_condenser();
  const auto data = qp_data(condenser);
  IpoptQpSolver solver(condenser.structure(), IpoptQpSolver::Options{});
  run_solver(state, solver, data);
}
BENCHMARK(BM_IpoptSolve)->Unit(benchmark::kMicrosecond);

void BM_ActiveSetSolve(benchmark::State& state) {
  const MpcCondenser condenser = paper_condenser();
  const auto data = qp_data(condenser);
  ActiveSetQpSolver solver(condenser.structure(), 100);
  run_solver(state, solver, data);
}
BENCHMARK(BM_ActiveSetSolve);

// Per-solve distribution of the active-set solver over the closed-loop run (timed one by one
// with steady_clock, whose own cost of some 20 ns is included).
void BM_ActiveSetSolveDistribution(benchmark::State& state) {
  const MpcCondenser condenser = paper_condenser();
  const auto data = qp_data(condenser);
  ActiveSetQpSolver solver(condenser.structure(), 100);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(5);
  std::vector<double> ns;
  ns.reserve(1 << 20);
  std::size_t i = 0;
  int iterations = 0;
  for (auto _ : state) {
    const QpData& d = data[i];
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(solver.solve(d.g, d.lbA, d.ubA, z, iterations));
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity())
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    i = (i + 1) % data.size();
  }
  std::sort(ns.begin(), ns.end());
  auto at = [&](double q) {
    return ns[static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1))];
  };
  state.counters["p50_ns"] = at(0.5);
  state.counters["p99_ns"] = at(0.99);
  state.counters["max_ns"] = ns.back();
}
BENCHMARK(BM_ActiveSetSolveDistribution);

void mpc_step(benchmark::State& state, QpSolverKind kind) {
  MpcConfig c;
  c.solver = kind;
  Mpc mpc(c);
  const auto& samples = closed_loop_states();
  MpcPlan plan;
  std::size_t i = 0;
  for (auto _ : state) {
    const Sample& s = samples[i];
    benchmark::DoNotOptimize(mpc.step(s.x, s.reference_mps, plan));
    benchmark::DoNotOptimize(plan.force_n);
    i = (i + 1) % samples.size();
  }
}

void BM_MpcStepActiveSet(benchmark::State& state) { mpc_step(state, QpSolverKind::kActiveSet); }
BENCHMARK(BM_MpcStepActiveSet);

void BM_MpcStepIpopt(benchmark::State& state) { mpc_step(state, QpSolverKind::kIpopt); }
BENCHMARK(BM_MpcStepIpopt)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace antisway::control
