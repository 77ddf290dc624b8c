// The MPC with a changing rope, per MPC period: rebuilding the model (two matrix exponentials),
// the condensed QP and the offsets, plus the solve (HoistingMpc::step with a new rope every call),
// against a same-run baseline of today's fixed-model Mpc::step, at the horizon that covers one
// period of the longest rope (2 pi sqrt(10 m / g) = 6.34 s: N_P = 263 at 24 ms). Per-call
// median/p99/max timed one by one with steady_clock (its own ~20 ns included), warm and with the
// caches cold (a 64 MiB buffer written between calls, outside the timed window), as the daemon's
// MPC thread sees it once per period. Two shapes: the paper's N_C = 5, and the antisway scheme's
// plans on a hoisted 10 m rope as tuning: auto makes them (N_P = 265, N_C = 32 moves; the
// stopping plan adds a terminal penalty at N_P).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

#include "control/hoisting_model.hpp"
#include "control/hoisting_mpc.hpp"
#include "control/mpc.hpp"

namespace antisway::control {
namespace {

constexpr int kLongRopeHorizon = 263;
constexpr int kAutoLongRopeHorizon = 265;  // ceil(6.34 s / 24 ms)
constexpr int kAutoMoves = 32;             // 0.2 N_P, at most kMaxControlHorizon

// terminal: the antisway stopping plan's penalty at N_P (weight N_P, stop_terminal_weight 1).
MpcConfig config(int horizon, int moves = 5, bool terminal = false) {
  MpcConfig c;
  c.prediction_horizon = horizon;
  c.control_horizon = moves;
  if (terminal) {
    c.terminal_step = horizon;
    c.terminal_weight = horizon;
  }
  return c;
}

MpcConfig config(const benchmark::State& state) {
  return config(static_cast<int>(state.range(0)), static_cast<int>(state.range(2)),
                state.range(3) != 0);
}

struct Sample {
  State x;
  double reference_mps;
  RopeMotion rope;
};

// A travel (button pressed 1-6 s, +300 N on the cart from 9 s) while the rope pays out from 1 m
// at 0.4 m/s (to 7 m at 15 s), on the linear time-varying plant, controlled by HoistingMpc.
const std::vector<Sample>& lift_states() {
  static const std::vector<Sample> samples = [] {
    const MpcConfig c = config(kLongRopeHorizon);
    HoistingMpc mpc(c);
    std::vector<Sample> out;
    State x = State::Zero();
    for (int k = 0; k * c.period_s < 15.0; ++k) {
      const double t = k * c.period_s;
      const RopeMotion rope{1.0 + 0.4 * t, 0.4, 0.0};
      const double w = (t >= 1.0 && t < 6.0) ? 1.0 : 0.0;
      out.push_back({x, w, rope});
      MpcPlan plan;
      mpc.step(x, w, rope, plan);
      const DiscreteModel d = discretize_zoh(hoisting_model(c.model, rope), c.period_s);
      x = d.Ad * x + d.Bd * (plan.force_n + (t >= 9.0 ? 300.0 : 0.0));
    }
    return out;
  }();
  return samples;
}

// Evicts the caches: every line of a buffer larger than the last-level cache is written.
void flush_caches() {
  static std::vector<std::uint8_t> buffer(64u << 20);
  static std::uint8_t round = 0;
  ++round;
  for (std::size_t i = 0; i < buffer.size(); i += 64) buffer[i] = round;
  benchmark::ClobberMemory();
}

template <typename Call>
void distribution(benchmark::State& state, bool cold, Call&& call) {
  const auto& samples = lift_states();
  std::vector<double> ns;
  ns.reserve(1 << 20);
  std::size_t i = 0;
  for (auto _ : state) {
    if (cold) {
      state.PauseTiming();
      flush_caches();
      state.ResumeTiming();
    }
    const auto t0 = std::chrono::steady_clock::now();
    call(samples[i]);
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity())
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    i = (i + 1) % samples.size();
  }
  std::sort(ns.begin(), ns.end());
  auto at = [&](double q) {
    return ns[static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1))];
  };
  state.counters["p50_us"] = at(0.5) / 1e3;
  state.counters["p99_us"] = at(0.99) / 1e3;
  state.counters["max_us"] = ns.back() / 1e3;
}

// Today's fixed-model step (the QP condensed once for 1.5 m) on the same states.
void BM_FixedModelStep(benchmark::State& state) {
  const bool cold = state.range(1) != 0;
  Mpc mpc(config(state));
  MpcPlan plan;
  distribution(state, cold, [&](const Sample& s) {
    benchmark::DoNotOptimize(mpc.step(s.x, s.reference_mps, plan));
    benchmark::DoNotOptimize(plan.force_n);
  });
}
// Cold runs: a fixed count, as the flush (~10 ms, untimed) would otherwise run for minutes.
constexpr int kColdCalls = 1000;

// np, cold, nc, terminal: the paper's shape at two horizons, then antisway's driving and
// stopping plans on the 10 m rope.
void shapes(benchmark::internal::Benchmark* b, int cold) {
  b->ArgNames({"np", "cold", "nc", "terminal"})
      ->Args({30, cold, 5, 0})
      ->Args({kLongRopeHorizon, cold, 5, 0})
      ->Args({kAutoLongRopeHorizon, cold, kAutoMoves, 0})
      ->Args({kAutoLongRopeHorizon, cold, kAutoMoves, 1});
}
void warm_shapes(benchmark::internal::Benchmark* b) { shapes(b, 0); }
void cold_shapes(benchmark::internal::Benchmark* b) { shapes(b, 1); }

BENCHMARK(BM_FixedModelStep)->Apply(warm_shapes);
BENCHMARK(BM_FixedModelStep)->Apply(cold_shapes)->Iterations(kColdCalls);

// Rebuild (a new rope every call: the rope pays out 9.6 mm per period) plus the solve.
void BM_RebuildAndSolve(benchmark::State& state) {
  const bool cold = state.range(1) != 0;
  HoistingMpc mpc(config(state), SwayWeights::kScaledWithRope);
  MpcPlan plan;
  distribution(state, cold, [&](const Sample& s) {
    benchmark::DoNotOptimize(mpc.step(s.x, s.reference_mps, s.rope, plan));
    benchmark::DoNotOptimize(plan.force_n);
  });
}
BENCHMARK(BM_RebuildAndSolve)->Apply(warm_shapes);
BENCHMARK(BM_RebuildAndSolve)->Apply(cold_shapes)->Iterations(kColdCalls);

// The model part of the rebuild alone: A(l, l') and its two zero-order holds (period, PID period).
void BM_ModelAndDiscretisation(benchmark::State& state) {
  const MpcConfig c = config(kLongRopeHorizon);
  distribution(state, state.range(0) != 0, [&](const Sample& s) {
    const LinearModel m = hoisting_model(c.model, s.rope);
    const DiscreteModel a = discretize_zoh(m, c.period_s);
    const DiscreteModel b = discretize_zoh(m, c.substep_period_s);
    benchmark::DoNotOptimize(a.Ad.data());
    benchmark::DoNotOptimize(b.Ad.data());
  });
}
BENCHMARK(BM_ModelAndDiscretisation)->ArgNames({"cold"})->Arg(0);
BENCHMARK(BM_ModelAndDiscretisation)->ArgNames({"cold"})->Arg(1)->Iterations(kColdCalls);

}  // namespace
}  // namespace antisway::control
