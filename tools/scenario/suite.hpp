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
};

std::span<const SuiteScheme> suite_schemes();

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
