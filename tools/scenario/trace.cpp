#include "tools/scenario/trace.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace antisway::scenario {

void write_trace_csv(const std::string& path, const std::vector<TraceRow>& rows) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write trace file " + path);
  std::fprintf(f, "%s\n", kTraceHeader);
  for (const TraceRow& r : rows) {
    std::fprintf(f, "%.4f,%.4f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", r.t, r.w, r.payload_vel,
                 r.cart_pos, r.cart_vel, r.theta, r.theta_dot, r.force, r.force_ff, r.disturbance);
  }
  if (std::fclose(f) != 0) throw std::runtime_error("error writing trace file " + path);
}

std::vector<TraceRow> read_trace_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read trace file " + path);
  std::string line;
  std::getline(in, line);
  if (line != kTraceHeader) throw std::runtime_error(path + ": unexpected header '" + line + "'");
  std::vector<TraceRow> rows;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    TraceRow r;
    char c[9];
    std::istringstream s(line);
    if (!(s >> r.t >> c[0] >> r.w >> c[1] >> r.payload_vel >> c[2] >> r.cart_pos >> c[3] >>
          r.cart_vel >> c[4] >> r.theta >> c[5] >> r.theta_dot >> c[6] >> r.force >> c[7] >>
          r.force_ff >> c[8] >> r.disturbance)) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": malformed trace row");
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace antisway::scenario
