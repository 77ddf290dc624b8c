#include "tools/scenario/suite.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <stdexcept>

namespace antisway::scenario {

namespace {

// The schemes every case runs. A new scheme: one more row.
// zv-pid-fixed: zv-pid whose shaper keeps the configured rope's frequency while the hoist moves
// (zv-pid follows the measured rope); without a hoist the two are the same run.
constexpr SuiteScheme kSchemes[] = {
    {"mpc", control::SchemeKind::kMpc},
    {"mpc-pid", control::SchemeKind::kMpcPid},
    {"zv-pid", control::SchemeKind::kZvPid},
    {"zv-pid-fixed", control::SchemeKind::kZvPid, nullptr, /*fixed_rope=*/true},
    {"pid", control::SchemeKind::kPid},
    {"antisway", control::SchemeKind::kAntisway},
};

}  // namespace

std::span<const SuiteScheme> suite_schemes() { return kSchemes; }

double rope_still_s(const RunResult& run) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double still = kNaN;
  for (std::size_t k = run.hoist.size(); k-- > 0;) {
    if (std::abs(run.hoist[k].reference_mps) >= kRopeStillMps) break;
    still = run.trace[k].t_s;
  }
  if (std::isnan(still) || still == run.trace.front().t_s) return kNaN;
  return still + kRopeSettleS;
}

SuiteTimeline suite_timeline(const ScenarioFile& f) {
  SuiteTimeline t;
  const control::Limits& l = f.controller.scheme.mpc.limits;
  t.speed_mps = f.controller.reference_speed_mps;
  t.force_limit_n = std::min(l.force_max_n, -l.force_min_n);
  t.rope_length_m = f.scenario.plant.crane.rope_length_m;
  t.gravity_mps2 = f.scenario.plant.crane.gravity_mps2;
  for (const auto& b : f.scenario.buttons) t.presses.push_back({b.press_s, b.release_s});
  for (const auto& d : f.scenario.disturbances) t.push_starts_s.push_back(d.start_s);
  return t;
}

std::vector<std::string> suite_case_paths(const std::string& dir) {
  std::vector<std::string> paths;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".yaml") paths.push_back(e.path().string());
  }
  std::sort(paths.begin(), paths.end());
  if (paths.empty()) throw std::runtime_error("no *.yaml case files in " + dir);
  return paths;
}

SuiteCase load_suite_case(const std::string& path) {
  SuiteCase c;
  c.path = path;
  c.name = std::filesystem::path(path).stem().string();
  c.file = load_scenario_file(path);
  if (c.file.controller.tuning != config::Tuning::kAuto) {
    throw std::runtime_error(path +
                             ": a suite case must say controller.tuning: auto (no per-case gains)");
  }
  if (c.file.scenario.buttons.empty()) {
    throw std::runtime_error(path + ": a suite case needs at least one button press");
  }
  c.timeline = suite_timeline(c.file);
  return c;
}

SuiteRun run_suite_case(const SuiteCase& c, const SuiteScheme& scheme) {
  ScenarioFile f = c.file;
  f.controller.scheme.kind = scheme.kind;
  if (scheme.adjust != nullptr) scheme.adjust(f.controller);
  SuiteRun r;
  RunOptions options{scheme.kind, /*use_estimator=*/true};
  options.follow_rope = !scheme.fixed_rope;
  r.run = run_scenario(f, options);
  // With a hoist the swing is measured on the rope where the hoist left it (the cases keep it
  // still from the last release on).
  SuiteTimeline timeline = c.timeline;
  if (!r.run.hoist.empty()) {
    timeline.rope_length_m = r.run.hoist.back().rope_length_m;
    timeline.rope_still_s = rope_still_s(r.run);
  }
  r.metrics = compute_suite_metrics(r.run.trace, timeline, r.run.solve_us, r.run.solve_failures);
  if (r.run.rope_length_estimate_m && r.run.hoist.empty()) {
    r.metrics.rope_estimate_error_pct =
        100.0 * std::abs(*r.run.rope_length_estimate_m - timeline.rope_length_m) /
        timeline.rope_length_m;
  }
  return r;
}

SuiteResult run_suite(const std::string& dir, const SuiteObserver& observer) {
  const auto t0 = std::chrono::steady_clock::now();
  SuiteResult result;
  for (const SuiteScheme& s : suite_schemes()) result.schemes.emplace_back(s.name);
  for (const std::string& path : suite_case_paths(dir)) {
    SuiteCaseResult cr;
    cr.c = load_suite_case(path);
    for (const SuiteScheme& s : suite_schemes()) {
      const SuiteRun run = run_suite_case(cr.c, s);
      if (observer) observer(cr.c, s, run);
      cr.per_scheme.push_back(run.metrics);
    }
    result.cases.push_back(std::move(cr));
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace antisway::scenario
