// Robustness sweep (issue 5): the paper's scenario over plant cart mass 30-70 kg, rope length
// 0.5-5 m and Coulomb friction 0-300 N (the plant only: the controller keeps Table I's model),
// for mpc and mpc-pid with the active-set solver, on worker threads that each build their own
// objects (run_scenario constructs scheme, plant and sensors per run). Two slices, one heat-map
// each: mass x rope at Coulomb 150 N, and Coulomb x rope at the paper's 49.4 kg.
//
// Usage: perf_robustness_sweep [--threads N] [--csv sweep.csv] (--help, --version). Prints a
// Markdown section.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/app/run_command_line.hpp"
#include "tools/perf/quantiles.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace {

using namespace antisway;
using Clock = std::chrono::steady_clock;

struct Point {
  const char* slice;
  control::SchemeKind scheme;
  double cart_mass_kg, rope_length_m, coulomb_n;
};

struct Outcome {
  double residual_sway_deg = 0, max_abs_theta_deg = 0, disturbance_residual_sway_deg = 0;
  int solve_failures = 0;
  double run_ms = 0;
};

std::vector<Point> sweep_points() {
  std::vector<double> ropes;
  for (int i = 1; i <= 10; ++i) ropes.push_back(0.5 * i);  // 0.5 .. 5 m
  std::vector<Point> points;
  for (control::SchemeKind scheme : {control::SchemeKind::kMpc, control::SchemeKind::kMpcPid}) {
    for (int i = 0; i <= 8; ++i) {  // 30 .. 70 kg
      for (double rope : ropes)
        points.push_back({"mass_rope", scheme, 30.0 + 5.0 * i, rope, 150.0});
    }
    for (int i = 0; i <= 6; ++i) {  // 0 .. 300 N
      for (double rope : ropes) points.push_back({"coulomb_rope", scheme, 49.4, rope, 50.0 * i});
    }
  }
  return points;
}

Outcome run_point(const Point& p) {
  scenario::ScenarioFile f = scenario::paper_scenario();
  f.scenario.plant.crane.cart_mass_kg = p.cart_mass_kg;
  f.scenario.plant.crane.rope_length_m = p.rope_length_m;
  f.scenario.plant.coulomb_static_n = p.coulomb_n;
  f.scenario.plant.coulomb_sliding_n = p.coulomb_n;
  f.controller.scheme.mpc.solver = control::QpSolverKind::kActiveSet;
  const auto t0 = Clock::now();
  const scenario::RunResult r = scenario::run_scenario(f, scenario::RunOptions{p.scheme, false});
  Outcome o;
  o.run_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  o.residual_sway_deg = r.metrics.residual_sway_deg;
  o.max_abs_theta_deg = r.metrics.max_abs_theta_deg;
  o.disturbance_residual_sway_deg = r.metrics.disturbance_residual_sway_deg;
  o.solve_failures = r.solve_failures;
  return o;
}

const char* name_of(control::SchemeKind k) { return control::to_string(k).data(); }

}  // namespace

int main(int argc, char** argv) {
  int threads = 2;
  std::string csv_path;
  CLI::App app{"perf_robustness_sweep: the paper's scenario over plant mass, rope and friction",
               "perf_robustness_sweep"};
  app.set_version_flag("--version", std::string("perf_robustness_sweep ") + ANTISWAY_VERSION);
  app.add_option("--threads", threads, "worker threads (default 2)");
  app.add_option("--csv", csv_path, "also write one row per point to this CSV file");
  if (const auto code = antisway::app::parse_command_line(app, argc, argv)) return *code;
  if (threads < 1) {
    std::fprintf(stderr, "--threads must be at least 1\n");
    return 2;
  }

  // The single paper run first, alone on the machine (as far as this process goes): how much
  // faster than real time one 15 s scenario is.
  std::vector<double> paper_ms;
  for (int i = 0; i < 7; ++i) {
    paper_ms.push_back(run_point({"paper", control::SchemeKind::kMpcPid, 49.4, 1.5, 150.0}).run_ms);
  }
  const double paper_median_ms = perf::median_of(paper_ms);
  const double duration_s = scenario::paper_scenario().scenario.duration_s;

  const std::vector<Point> points = sweep_points();
  std::vector<Outcome> outcomes(points.size());
  std::atomic<std::size_t> next{0};
  const auto t0 = Clock::now();
  std::vector<std::thread> workers;
  for (int w = 0; w < threads; ++w) {
    workers.emplace_back([&] {
      for (std::size_t i = next++; i < points.size(); i = next++)
        outcomes[i] = run_point(points[i]);
    });
  }
  for (auto& t : workers) t.join();
  const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();

  if (!csv_path.empty()) {
    std::ofstream csv(csv_path);
    csv << "slice,scheme,cart_mass_kg,rope_length_m,coulomb_n,residual_sway_deg,"
           "max_abs_theta_deg,disturbance_residual_sway_deg,solve_failures,run_ms\n";
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Point& p = points[i];
      const Outcome& o = outcomes[i];
      csv << p.slice << ',' << name_of(p.scheme) << ',' << p.cart_mass_kg << ',' << p.rope_length_m
          << ',' << p.coulomb_n << ',' << o.residual_sway_deg << ',' << o.max_abs_theta_deg << ','
          << o.disturbance_residual_sway_deg << ',' << o.solve_failures << ',' << o.run_ms << '\n';
    }
  }

  std::vector<double> run_ms;
  int failures = 0;
  for (const Outcome& o : outcomes) {
    run_ms.push_back(o.run_ms);
    failures += o.solve_failures;
  }
  const perf::Quantiles q = perf::quantiles(run_ms);
  std::printf("## Offline speed and robustness sweep\n\n");
  std::printf("| measure | value | goal |\n|---|---|---|\n");
  std::printf(
      "| 15 s paper scenario (MPC-PID, active set), median of 7 | %.1f ms = %.0fx real "
      "time | >= 500x (%s) |\n",
      paper_median_ms, duration_s * 1e3 / paper_median_ms,
      duration_s * 1e3 / paper_median_ms >= 500 ? "met" : "missed");
  std::printf("| sweep: %zu runs on %d threads | %.1f s wall | < 60 s (%s) |\n", points.size(),
              threads, wall_s, wall_s < 60 ? "met" : "missed");
  std::printf("| sweep run time per run min / median / max | %.1f / %.1f / %.1f ms | |\n", q.min,
              q.median, q.max);
  std::printf("| sweep throughput | %.0fx real time (all threads) | |\n",
              duration_s * static_cast<double>(points.size()) / wall_s);
  std::printf("| MPC solves not optimal, whole sweep | %d | |\n\n", failures);

  std::printf(
      "Residual sway (half peak-to-peak theta over 7-9 s, degrees) per scheme and slice:\n\n");
  std::printf("| scheme | slice | runs | min | median | max |\n|---|---|---|---|---|---|\n");
  for (control::SchemeKind scheme : {control::SchemeKind::kMpc, control::SchemeKind::kMpcPid}) {
    for (const char* slice : {"mass_rope", "coulomb_rope"}) {
      std::vector<double> sway;
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (points[i].scheme == scheme && std::string(points[i].slice) == slice) {
          sway.push_back(outcomes[i].residual_sway_deg);
        }
      }
      const perf::Quantiles s = perf::quantiles(sway);
      std::printf("| %s | %s | %zu | %.3f | %.3f | %.3f |\n", name_of(scheme), slice, s.count,
                  s.min, s.median, s.max);
    }
  }
  return 0;
}
