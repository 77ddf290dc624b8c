#include "daemon/ctl/trace_csv.hpp"

#include <cstdio>

namespace antisway::ctl {

void append_trace_csv_rows(std::string& out, std::span<const TraceRow> rows) {
  char line[320];
  for (const TraceRow& r : rows) {
    const int n =
        std::snprintf(line, sizeof line, "%.4f,%.4f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                      r.t_s, r.w_mps, r.payload_vel_mps, r.cart_pos_m, r.cart_vel_mps, r.theta_rad,
                      r.theta_dot_radps, r.force_N, r.force_ff_N, r.disturbance_N);
    if (n > 0) out.append(line, static_cast<std::size_t>(n) < sizeof line ? n : sizeof line - 1);
  }
}

}  // namespace antisway::ctl
