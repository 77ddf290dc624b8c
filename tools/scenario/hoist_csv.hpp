#pragma once
// A hoisting run's rope beside its trace: hoist.csv, one row per trace row, so that trace.csv
// keeps the daemon's format (ctl::kTraceCsvHeader) with or without a hoist.

#include <string>

#include "tools/scenario/scenario_runner.hpp"

namespace antisway::scenario {

inline constexpr const char* kHoistCsvHeader = "t,rope_length_m,rope_speed_mps,hoist_reference_mps";

// Writes DIR/hoist.csv when the run had a hoist (nothing otherwise). Throws std::runtime_error
// naming the file when it cannot be written.
void write_hoist_csv(const std::string& dir, const RunResult& run);

}  // namespace antisway::scenario
