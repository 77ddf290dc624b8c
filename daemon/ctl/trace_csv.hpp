// The trace rows `antiswayctl trace` fetches, in the same CSV columns and number format as
// crane-scenario's trace.csv (tools/scenario/trace.hpp), so the same plotting and metrics scripts
// read both.
#pragma once

#include <span>
#include <string>

namespace antisway::ctl {

// One row per PID period, SI units, theta in rad.
struct TraceRow {
  double t_s = 0;    // time since the daemon started
  double w_mps = 0;  // operator's payload velocity reference
  double payload_vel_mps = 0;
  double cart_pos_m = 0;
  double cart_vel_mps = 0;
  double theta_rad = 0;
  double theta_dot_radps = 0;
  double force_N = 0;        // total force command
  double force_ff_N = 0;     // MPC feedforward part
  double disturbance_N = 0;  // estimated disturbance
};

inline constexpr const char* kTraceCsvHeader =
    "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance";

// Appends one line per row (no header).
void append_trace_csv_rows(std::string& out, std::span<const TraceRow> rows);

}  // namespace antisway::ctl
