#pragma once

#include <string>

namespace antisway::scenario {

// crane-scenario --suite DIR --out OUT: runs the suite, writes OUT/suite.md, OUT/suite.csv, the
// traces of the worst cases (OUT/traces/<case>/<scheme>/trace.csv; every case with all_traces) and
// the figure OUT/worst_cases.png (tools_dir/plot_suite.py with /usr/bin/python3; skipped if plot is
// false). Prints the summary. Returns the process exit code.
int suite_command(const std::string& dir, const std::string& out, bool all_traces, bool plot,
                  const std::string& tools_dir);

}  // namespace antisway::scenario
