// The trace row and its CSV, the one vocabulary of every trace: `antiswayctl trace` (the
// daemon's ring), crane-scenario's trace.csv, the lockstep harness against crane-sim and
// antiswayd-sim, so the same plotting and metrics scripts (tools/plot_scenario.py,
// metrics_table.py) read all of them. It lives here, the lowest layer that needs it, since the
// daemon may not include the tools.
//
// Format: the header kTraceCsvHeader, then one line per row: t and w with 4 decimals, the rest
// with 9 significant digits ("%.9g"), '\n' line ends. write_csv_file is the one CSV file writer
// (crane-sim's plant trace, with its own columns, goes through it too).
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace antisway::ctl {

// One row per PID period, SI units, theta in rad.
struct TraceRow {
  double t_s = 0;    // time since the run (or the daemon) started
  double w_mps = 0;  // operator's payload velocity reference
  double payload_vel_mps = 0;
  double cart_pos_m = 0;
  double cart_vel_mps = 0;
  double theta_rad = 0;
  double theta_dot_radps = 0;
  double force_N = 0;        // total force command
  double force_ff_N = 0;     // MPC feedforward part
  double disturbance_N = 0;  // external (scenario) or estimated (daemon) disturbance
};

inline constexpr const char* kTraceCsvHeader =
    "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance";

// Appends one line per row (no header).
void append_trace_csv_rows(std::string& out, std::span<const TraceRow> rows);

// Writes `header`, a newline, then the lines `append_row(out, k)` appends for k = 0..rows-1,
// formatted in chunks so that a long trace needs no second copy in memory. Returns false when
// the file cannot be written.
using CsvRowFormatter = std::function<void(std::string& out, std::size_t row)>;
bool write_csv_file(const std::string& path, const char* header, std::size_t rows,
                    const CsvRowFormatter& append_row);

// A trace.csv with kTraceCsvHeader. Both throw std::runtime_error naming the file (and the line)
// when it cannot be written or read, or the header or a row is not the trace's.
void write_trace_csv(const std::string& path, std::span<const TraceRow> rows);
std::vector<TraceRow> read_trace_csv(const std::string& path);

}  // namespace antisway::ctl
