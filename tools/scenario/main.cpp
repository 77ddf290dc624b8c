// crane-scenario: runs the paper's section V scenario offline against the nonlinear crane and
// writes the trace, the metrics and (with --plot) the figures; with --suite, the crane-family
// suite.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "common/config/config_error.hpp"
#include "daemon/app/run_command_line.hpp"
#include "tools/scenario/hoist_csv.hpp"
#include "tools/scenario/scenario_runner.hpp"
#include "tools/scenario/suite_command.hpp"

#ifndef ANTISWAY_TOOLS_DIR
#define ANTISWAY_TOOLS_DIR "tools"
#endif

namespace {

using antisway::control::SchemeKind;
namespace sc = antisway::scenario;

int plot(const std::vector<std::string>& runs, const std::string& out) {
  std::string cmd = "/usr/bin/python3 " ANTISWAY_TOOLS_DIR "/plot_scenario.py --out '" + out + "'";
  for (const auto& r : runs) cmd += " '" + r + "'";
  return std::system(cmd.c_str());
}

int table(const std::vector<std::string>& runs, const std::string& out_file) {
  std::string cmd = "/usr/bin/python3 " ANTISWAY_TOOLS_DIR "/metrics_table.py";
  for (const auto& r : runs) cmd += " '" + r + "'";
  cmd += " > '" + out_file + "'";
  return std::system(cmd.c_str());
}

void run_one(const sc::ScenarioFile& f, SchemeKind kind, bool estimator, const std::string& dir,
             bool fixed_rope = false) {
  std::filesystem::create_directories(dir);
  sc::RunOptions options{kind, estimator};
  options.follow_rope = !fixed_rope;
  const sc::RunResult r = sc::run_scenario(f, options);
  antisway::ctl::write_trace_csv(dir + "/trace.csv", r.trace);
  sc::write_hoist_csv(dir, r);
  const sc::RunLabel label{std::string(antisway::control::to_string(kind)), estimator};
  sc::write_metrics_json(dir + "/metrics.json", r.metrics, &label);
  std::cout << "== " << antisway::control::to_string(kind) << " -> " << dir << "\n"
            << sc::metrics_json(r.metrics);
  if (r.solve_failures > 0) {
    std::cout << "warning: " << r.solve_failures << " of " << r.solve_us.size()
              << " MPC solves did not reach the optimum\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string config, out, scheme_name, suite;
  bool all = false, estimator = false, want_plot = false, all_traces = false, no_plot = false;
  bool fixed_rope = false;
  CLI::App app{
      "crane-scenario: the paper's section V scenario (or a scenario file) offline against the "
      "nonlinear crane: trace, metrics and figures; with --suite, the crane-family suite",
      "crane-scenario"};
  app.set_version_flag("--version", std::string("crane-scenario ") + ANTISWAY_VERSION);
  CLI::Option* config_opt =
      app.add_option("--config", config, "scenario YAML (default: the paper's section V values)");
  app.add_option("--out", out, "output directory")->required();
  CLI::Option* scheme_opt =
      app.add_option("--scheme", scheme_name, "controller scheme to run")
          ->check(CLI::IsMember({"mpc-pid", "mpc", "zv-pid", "pid", "antisway"}));
  CLI::Option* all_opt = app.add_flag(
      "--all", all, "run all five schemes into DIR/<scheme>/ and write DIR/comparison.md");
  CLI::Option* estimator_opt =
      app.add_flag("--estimator", estimator,
                   "the controller sees the Kalman estimate from simulated noisy sensors");
  CLI::Option* fixed_rope_opt = app.add_flag(
      "--fixed-rope", fixed_rope,
      "with a hoist (plant.hoist): the scheme is not told the measured rope and keeps the "
      "configured one (the baseline of a controller that does not follow the hoist)");
  CLI::Option* plot_opt = app.add_flag(
      "--plot", want_plot, "write PNG figures (DIR/ or DIR/plots/) with /usr/bin/python3");
  CLI::Option* suite_opt = app.add_option(
      "--suite", suite,
      "every *.yaml case of DIR with every scheme (estimator, tuning: auto): DIR/suite.md, "
      "suite.csv, worst_cases.png, traces/ of the worst cases");
  app.add_flag("--traces", all_traces,
               "with --suite: write the traces of every case, not only the worst");
  app.add_flag("--no-plot", no_plot, "with --suite: no figure");
  scheme_opt->excludes(all_opt);
  for (CLI::Option* o :
       {config_opt, scheme_opt, all_opt, estimator_opt, plot_opt, fixed_rope_opt}) {
    suite_opt->excludes(o);
  }
  if (const auto code = antisway::app::parse_command_line(app, argc, argv)) return *code;
  if (suite.empty() && !all && scheme_name.empty()) {
    std::fprintf(stderr, "crane-scenario: one of --scheme, --all or --suite is required\n");
    return 2;
  }
  if (!suite.empty()) {
    try {
      return sc::suite_command(suite, out, all_traces, !no_plot, ANTISWAY_TOOLS_DIR);
    } catch (const antisway::config::ConfigError& e) {
      std::cerr << "crane-scenario: invalid suite case:\n" << e.what() << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "crane-scenario: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    const sc::ScenarioFile f =
        config.empty() ? sc::paper_scenario() : sc::load_scenario_file(config);
    if (f.daemon_sections_ignored) {
      std::cerr << "crane-scenario: " << config
                << ": the daemon's sections (can, drive, rt, safety, ...) are checked and not used "
                   "offline; the plant is the paper's unless the file has plant and scenario\n";
    }
    if (all) {
      std::vector<std::string> runs;
      for (SchemeKind k : {SchemeKind::kMpcPid, SchemeKind::kMpc, SchemeKind::kZvPid,
                           SchemeKind::kPid, SchemeKind::kAntisway}) {
        const std::string dir = out + "/" + std::string(antisway::control::to_string(k));
        run_one(f, k, estimator, dir, fixed_rope);
        runs.push_back(dir);
      }
      if (table(runs, out + "/comparison.md") != 0)
        std::cerr << "crane-scenario: metrics table failed\n";
      else
        std::cout << "comparison table: " << out << "/comparison.md\n";
      if (want_plot && plot(runs, out + "/plots") != 0) return 1;
    } else {
      SchemeKind kind;
      if (!antisway::control::scheme_from_string(scheme_name, kind)) {
        std::cerr << "crane-scenario: unknown scheme '" << scheme_name
                  << "' (mpc-pid, mpc, zv-pid, pid, antisway)\n";
        return 2;
      }
      run_one(f, kind, estimator, out, fixed_rope);
      if (want_plot && plot({out}, out) != 0) return 1;
    }
  } catch (const antisway::config::ConfigError& e) {
    std::cerr << "crane-scenario: invalid configuration:\n" << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "crane-scenario: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
