#include "tools/scenario/suite_command.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "tools/scenario/hoist_csv.hpp"
#include "tools/scenario/suite_report.hpp"

namespace antisway::scenario {

namespace {

void write_run_trace(const std::string& out, const SuiteCase& c, const SuiteScheme& s,
                     const SuiteRun& run) {
  const std::string dir = out + "/traces/" + c.name + "/" + s.name;
  std::filesystem::create_directories(dir);
  ctl::write_trace_csv(dir + "/trace.csv", run.run.trace);
  write_hoist_csv(dir, run.run);
}

}  // namespace

int suite_command(const std::string& dir, const std::string& out, bool all_traces, bool plot,
                  const std::string& tools_dir) {
  std::filesystem::create_directories(out);
  std::filesystem::remove_all(out + "/traces");  // no stale traces of an earlier run
  SuiteObserver observer = nullptr;
  if (all_traces) {
    observer = [&](const SuiteCase& c, const SuiteScheme& s, const SuiteRun& r) {
      write_run_trace(out, c, s, r);
    };
  }
  const SuiteResult result = run_suite(dir, observer);
  write_text_file(out + "/suite.csv", suite_csv(result));
  write_text_file(out + "/suite.md", suite_markdown(result));

  // The worst cases again (the runs are deterministic) for their traces and the figure.
  std::string worst_list;
  for (std::size_t i : worst_cases(result, 6)) {
    const SuiteCase& c = result.cases[i].c;
    worst_list += c.name + "\n";
    if (!all_traces) {
      for (const SuiteScheme& s : suite_schemes()) write_run_trace(out, c, s, run_suite_case(c, s));
    }
  }
  write_text_file(out + "/worst_cases.txt", worst_list);
  std::cout << "crane-family suite: " << result.cases.size() << " cases x " << result.schemes.size()
            << " schemes in " << result.wall_s << " s -> " << out << "/suite.md, " << out
            << "/suite.csv\n";
  if (plot) {
    const std::string cmd =
        "/usr/bin/python3 '" + tools_dir + "/plot_suite.py' --suite '" + out + "'";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "crane-scenario: the suite figure failed (" << cmd << ")\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace antisway::scenario
