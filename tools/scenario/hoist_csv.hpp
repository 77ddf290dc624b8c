#pragma once
// A hoisting run's rope beside its trace: hoist.csv, one row per trace row, so that trace.csv
// keeps the daemon's format (ctl::kTraceCsvHeader) with or without a hoist.

#include <string>

#include "tools/scenario/scenario_runner.hpp"

namespace antisway::scenario {

inline constexpr const char* kHoistCsvHeader = "t,rope_length_m,rope_speed_mps,hoist_reference_mps";

// Writes DIR/hoist.csv, row k at trace[k]'s time, when there are hoist rows (nothing otherwise;
// at most as many rows as the trace). Throws std::runtime_error naming the file when it cannot be
// written.
void write_hoist_csv(const std::string& dir, const std::vector<ctl::TraceRow>& trace,
                     const std::vector<HoistRow>& hoist);
inline void write_hoist_csv(const std::string& dir, const RunResult& run) {
  write_hoist_csv(dir, run.trace, run.hoist);
}

}  // namespace antisway::scenario
