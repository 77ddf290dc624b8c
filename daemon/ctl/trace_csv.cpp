#include "daemon/ctl/trace_csv.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

bool write_csv_file(const std::string& path, const char* header, std::size_t rows,
                    const CsvRowFormatter& append_row) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  constexpr std::size_t kChunkBytes = 1 << 16;
  std::string chunk = std::string(header) + "\n";
  chunk.reserve(kChunkBytes + 512);
  bool ok = true;
  for (std::size_t k = 0; k < rows && ok; ++k) {
    append_row(chunk, k);
    if (chunk.size() >= kChunkBytes) {
      ok = std::fwrite(chunk.data(), 1, chunk.size(), f) == chunk.size();
      chunk.clear();
    }
  }
  if (ok && !chunk.empty()) ok = std::fwrite(chunk.data(), 1, chunk.size(), f) == chunk.size();
  return (std::fclose(f) == 0) && ok;
}

void write_trace_csv(const std::string& path, std::span<const TraceRow> rows) {
  const bool ok = write_csv_file(
      path, kTraceCsvHeader, rows.size(),
      [&](std::string& out, std::size_t k) { append_trace_csv_rows(out, rows.subspan(k, 1)); });
  if (!ok) throw std::runtime_error("cannot write trace file " + path);
}

std::vector<TraceRow> read_trace_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read trace file " + path);
  std::string line;
  std::getline(in, line);
  if (line != kTraceCsvHeader) {
    throw std::runtime_error(path + ": unexpected header '" + line + "'");
  }
  std::vector<TraceRow> rows;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    TraceRow r;
    char c[9];
    std::istringstream s(line);
    if (!(s >> r.t_s >> c[0] >> r.w_mps >> c[1] >> r.payload_vel_mps >> c[2] >> r.cart_pos_m >>
          c[3] >> r.cart_vel_mps >> c[4] >> r.theta_rad >> c[5] >> r.theta_dot_radps >> c[6] >>
          r.force_N >> c[7] >> r.force_ff_N >> c[8] >> r.disturbance_N)) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": malformed trace row");
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace antisway::ctl
