#pragma once
// The crane-family suite (README, "The crane-family suite"): every case file of a folder, every
// scheme of suite_schemes(), always through the Kalman estimator and with controller.tuning: auto.

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "tools/scenario/scenario_runner.hpp"
#include "tools/scenario/suite_metrics.hpp"

namespace antisway::scenario {

// One column group of the suite. To judge a new scheme on every case, add one row to the table in
// suite.cpp: its name, its kind and, if it needs any, the settings it adds on top of the case's
// auto-tuned configuration (the four baselines add none).
struct SuiteScheme {
  const char* name;
  control::SchemeKind kind;
  void (*adjust)(config::ControllerConfig&) = nullptr;
  // With a hoist, the scheme is not told the measured rope (RunOptions::follow_rope = false):
  // the baseline of a shaper tuned once for the configured rope. Without a hoist, the same run.
  bool fixed_rope = false;
};

std::span<const SuiteScheme> suite_schemes();

// A hoisting run's rope counts as still once its reference is below this speed for good.
inline constexpr double kRopeStillMps = 0.001;
// The drive's speed loop follows its reference within about three of its time constants
// (1 / speed_bandwidth_rad_s: 0.15 s at the default 20 rad/s); the rope counts as still that long
// after its reference has stopped.
inline constexpr double kRopeSettleS = 0.15;
// With a hoist: when the hoist's motion ended, kRopeSettleS after the start of the final stretch
// in which its reference stays below kRopeStillMps (NaN without a hoist, when it never moved,
// or when it still moves at the end). The reference, not the measured rope speed: a swinging load
// makes the drive's speed loop wobble by millimetres per second for as long as it swings.
double rope_still_s(const RunResult& run);

struct SuiteCase {
  std::string name;  // the file name without .yaml
  std::string path;
  ScenarioFile file;
  SuiteTimeline timeline;
};

// The metrics' view of a scenario: alpha, force limit, the plant's rope, presses and pushes.
SuiteTimeline suite_timeline(const ScenarioFile& f);

// The *.yaml files of `dir`, sorted by name. Throws std::runtime_error if there is none.
std::vector<std::string> suite_case_paths(const std::string& dir);

// Reads a case with the strict scenario reader (config::ConfigError with every issue). A case must
// say controller.tuning: auto and have at least one button press (std::runtime_error otherwise).
SuiteCase load_suite_case(const std::string& path);

struct SuiteRun {
  SuiteMetrics metrics;
  RunResult run;
};

// One case with one scheme, through the estimator.
SuiteRun run_suite_case(const SuiteCase& c, const SuiteScheme& scheme);

struct SuiteCaseResult {
  SuiteCase c;
  std::vector<SuiteMetrics> per_scheme;  // in suite_schemes() order
};

struct SuiteResult {
  std::vector<std::string> schemes;
  std::vector<SuiteCaseResult> cases;
  double wall_s = 0.0;
};

// Called after every run (e.g. to write its trace).
using SuiteObserver = std::function<void(const SuiteCase&, const SuiteScheme&, const SuiteRun&)>;

// Runs every case of `dir` with every scheme (sequentially, so the solve times are not disturbed by
// a second thread of the suite).
SuiteResult run_suite(const std::string& dir, const SuiteObserver& observer = nullptr);

}  // namespace antisway::scenario
