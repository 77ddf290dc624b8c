#pragma once

#include <string>
#include <vector>

namespace antisway::scenario {

// One row of a scenario trace, SI units, theta in rad, one row per PID period.
struct TraceRow {
  double t = 0, w = 0, payload_vel = 0, cart_pos = 0, cart_vel = 0, theta = 0, theta_dot = 0;
  double force = 0, force_ff = 0, disturbance = 0;
};

inline constexpr const char* kTraceHeader =
    "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance";

// Throws std::runtime_error naming the file when it cannot be written or read.
void write_trace_csv(const std::string& path, const std::vector<TraceRow>& rows);
std::vector<TraceRow> read_trace_csv(const std::string& path);

}  // namespace antisway::scenario
