// crane-scenario: runs the paper's section V scenario offline against the nonlinear crane and
// writes the trace, the metrics and (with --plot) the figures; with --suite, the crane-family
// suite.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "common/config/config_error.hpp"
#include "tools/scenario/scenario_runner.hpp"
#include "tools/scenario/suite_command.hpp"

#ifndef ANTISWAY_TOOLS_DIR
#define ANTISWAY_TOOLS_DIR "tools"
#endif

namespace {

using antisway::control::SchemeKind;
namespace sc = antisway::scenario;

void usage() {
  std::cerr
      << "usage: crane-scenario [--config FILE] (--scheme mpc-pid|mpc|zv-pid|pid|antisway | --all) "
         "--out DIR\n"
         "                      [--estimator] [--plot]\n"
         "       crane-scenario --suite CASE_DIR --out DIR [--traces] [--no-plot]\n"
         "  --config FILE  scenario YAML (default: the paper's section V values)\n"
         "  --scheme NAME  controller scheme to run\n"
         "  --all          run all five schemes into DIR/<scheme>/ and write DIR/comparison.md\n"
         "  --estimator    the controller sees the Kalman estimate from simulated noisy sensors\n"
         "  --plot         write PNG figures (DIR/ or DIR/plots/) with /usr/bin/python3\n"
         "  --suite DIR    every *.yaml case of DIR with every scheme (estimator, tuning: auto):\n"
         "                 DIR/suite.md, suite.csv, worst_cases.png, traces/ of the worst cases\n"
         "  --traces       with --suite: write the traces of every case, not only the worst\n"
         "  --no-plot      with --suite: no figure\n";
}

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

void run_one(const sc::ScenarioFile& f, SchemeKind kind, bool estimator, const std::string& dir) {
  std::filesystem::create_directories(dir);
  const sc::RunResult r = sc::run_scenario(f, sc::RunOptions{kind, estimator});
  sc::write_trace_csv(dir + "/trace.csv", r.trace);
  sc::write_metrics_json(dir + "/metrics.json", r.metrics);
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
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string& v) {
      if (i + 1 >= argc) {
        std::cerr << "crane-scenario: " << a << " needs a value\n";
        std::exit(2);
      }
      v = argv[++i];
    };
    if (a == "--config")
      value(config);
    else if (a == "--out")
      value(out);
    else if (a == "--scheme")
      value(scheme_name);
    else if (a == "--all")
      all = true;
    else if (a == "--estimator")
      estimator = true;
    else if (a == "--plot")
      want_plot = true;
    else if (a == "--suite")
      value(suite);
    else if (a == "--traces")
      all_traces = true;
    else if (a == "--no-plot")
      no_plot = true;
    else if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else {
      std::cerr << "crane-scenario: unknown argument '" << a << "'\n";
      usage();
      return 2;
    }
  }
  if (!suite.empty()) {
    if (out.empty() || all || !scheme_name.empty() || !config.empty() || estimator || want_plot) {
      std::cerr << "crane-scenario: --suite takes only --out, --traces and --no-plot\n";
      usage();
      return 2;
    }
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
  if (out.empty() || (all == !scheme_name.empty())) {
    usage();
    return 2;
  }
  try {
    const sc::ScenarioFile f =
        config.empty() ? sc::paper_scenario() : sc::load_scenario_file(config);
    if (all) {
      std::vector<std::string> runs;
      for (SchemeKind k : {SchemeKind::kMpcPid, SchemeKind::kMpc, SchemeKind::kZvPid,
                           SchemeKind::kPid, SchemeKind::kAntisway}) {
        const std::string dir = out + "/" + std::string(antisway::control::to_string(k));
        run_one(f, k, estimator, dir);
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
      run_one(f, kind, estimator, out);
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
