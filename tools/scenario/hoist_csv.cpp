#include "tools/scenario/hoist_csv.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace antisway::scenario {

void write_hoist_csv(const std::string& dir, const std::vector<ctl::TraceRow>& trace,
                     const std::vector<HoistRow>& hoist) {
  if (hoist.empty()) return;
  const std::string path = dir + "/hoist.csv";
  const std::size_t rows = std::min(hoist.size(), trace.size());
  const bool ok = ctl::write_csv_file(
      path, kHoistCsvHeader, rows, [&trace, &hoist](std::string& out, std::size_t k) {
        char line[128];
        const HoistRow& h = hoist[k];
        const int n = std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g\n", trace[k].t_s,
                                    h.rope_length_m, h.rope_speed_mps, h.reference_mps);
        out.append(line, static_cast<std::size_t>(n));
      });
  if (!ok) throw std::runtime_error("cannot write " + path);
}

}  // namespace antisway::scenario
