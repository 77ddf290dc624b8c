#include "tools/scenario/suite_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>

namespace antisway::scenario {

namespace {

using Getter = std::function<std::optional<double>(const SuiteMetrics&)>;

struct Column {
  const char* key;    // suite.csv
  const char* label;  // suite.md
  Getter get;         // nullopt: not applicable (e.g. no MPC)
  bool nan_is_never;  // NaN: "never", ranked last (settling); otherwise undefined, "–" and skipped
};

const std::vector<Column>& columns() {
  static const std::vector<Column> c = {
      {"residual_swing_mm", "residual swing [mm]",
       [](const SuiteMetrics& m) { return m.residual_swing_mm; }, false},
      {"residual_swing_deg", "residual swing [deg]",
       [](const SuiteMetrics& m) { return m.residual_swing_deg; }, false},
      {"swing_after_stop_mm", "swing after stop [mm]",
       [](const SuiteMetrics& m) { return m.swing_after_stop_mm; }, true},
      {"settling_s", "settling [s]", [](const SuiteMetrics& m) { return m.settling_s; }, true},
      {"stop_distance_m", "stop distance [m]",
       [](const SuiteMetrics& m) { return m.stop_distance_m; }, true},
      {"peak_sway_deg", "peak sway driving [deg]",
       [](const SuiteMetrics& m) { return m.peak_sway_deg; }, false},
      {"rms_speed_error_pct", "RMS speed error [% of alpha]",
       [](const SuiteMetrics& m) { return m.rms_speed_error_pct; }, false},
      {"chatter_per_s", "force chatter [1/s]",
       [](const SuiteMetrics& m) { return m.chatter_per_s; }, false},
      {"solve_us_median", "MPC solve median [us]",
       [](const SuiteMetrics& m) { return m.solve_us_median; }, false},
      {"solve_us_p99", "MPC solve p99 [us]", [](const SuiteMetrics& m) { return m.solve_us_p99; },
       false},
      {"solve_us_max", "MPC solve max [us]", [](const SuiteMetrics& m) { return m.solve_us_max; },
       false},
      {"solves_not_optimal", "MPC solves not optimal",
       [](const SuiteMetrics& m) -> std::optional<double> {
         if (!m.solve_us_median) return std::nullopt;
         return static_cast<double>(m.solves_not_optimal);
       },
       false},
      {"rope_estimate_error_pct", "rope length estimate error [%]",
       [](const SuiteMetrics& m) { return m.rope_estimate_error_pct; }, false},
  };
  return c;
}

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string cell(const Column& c, const std::optional<double>& v) {
  if (!v || (std::isnan(*v) && !c.nan_is_never)) return "–";
  if (std::isnan(*v)) return "never";
  return num(*v);
}

// The values of a column that take part in the ranking: NaN as +inf where it means "never",
// left out where it means "undefined".
std::optional<double> ranked(const Column& c, const SuiteMetrics& m) {
  const std::optional<double> v = c.get(m);
  if (!v) return std::nullopt;
  if (std::isnan(*v)) {
    if (!c.nan_is_never) return std::nullopt;
    return std::numeric_limits<double>::infinity();
  }
  return v;
}

std::string csv_field(const std::optional<double>& v) {
  if (!v || std::isnan(*v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", *v);
  return b;
}

std::string md_escape(std::string s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|')
      out += "\\|";
    else if (ch == '\n')
      out += ' ';
    else
      out += ch;
  }
  return out;
}

}  // namespace

std::string suite_csv(const SuiteResult& r) {
  std::string s = "case,scheme";
  for (const Column& c : columns()) s += std::string(",") + c.key;
  s += ",last_release_s,residual_from_s,residual_to_s,stopped_s,rope_length_m,pendulum_period_s,"
       "speed_mps,"
       "force_limit_n\n";
  for (const SuiteCaseResult& cr : r.cases) {
    const SuiteTimeline& t = cr.c.timeline;
    for (std::size_t k = 0; k < cr.per_scheme.size(); ++k) {
      const SuiteMetrics& m = cr.per_scheme[k];
      s += cr.c.name + "," + r.schemes[k];
      for (const Column& c : columns()) s += "," + csv_field(c.get(m));
      for (double v : {t.last_release_s(), m.residual_from_s, m.residual_to_s, m.stopped_s,
                       m.rope_length_m, m.pendulum_period_s, t.speed_mps, t.force_limit_n}) {
        s += "," + csv_field(v);
      }
      s += "\n";
    }
  }
  return s;
}

std::string suite_markdown(const SuiteResult& r) {
  const std::size_t ns = r.schemes.size();
  std::string s = "# Crane-family suite\n\n";
  s += std::to_string(r.cases.size()) + " cases x " + std::to_string(ns) +
       " schemes, every run through the Kalman estimator with `controller.tuning: auto`; " +
       num(r.wall_s) +
       " s wall time. Lower is better everywhere; the best of each row in **bold**.\n\n";

  // Summary: median and worst over the cases, per scheme.
  s += "## Summary over the cases\n\n| metric |";
  for (const auto& n : r.schemes) s += " " + n + " median | " + n + " worst |";
  s += "\n|---|";
  for (std::size_t k = 0; k < ns; ++k) s += "---:|---:|";
  s += "\n";
  for (const Column& c : columns()) {
    std::string row = std::string("| ") + c.label + " |";
    bool any = false;
    for (std::size_t k = 0; k < ns; ++k) {
      std::vector<double> v;
      double worst = -std::numeric_limits<double>::infinity();
      std::string worst_case;
      for (const auto& cr : r.cases) {
        const auto x = ranked(c, cr.per_scheme[k]);
        if (!x) continue;
        v.push_back(*x);
        if (*x > worst) {
          worst = *x;
          worst_case = cr.c.name;
        }
      }
      if (v.empty()) {
        row += " – | – |";
        continue;
      }
      any = true;
      std::sort(v.begin(), v.end());
      const double med =
          v.size() % 2 == 1 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
      auto text = [](double x) { return std::isinf(x) ? std::string("never") : num(x); };
      row += " " + text(med) + " | " + text(worst) + (worst > 0.0 ? " (" + worst_case + ")" : "") +
             " |";
    }
    if (any) s += row + "\n";
  }

  // One row per case, one column per metric and scheme.
  s += "\n## Per case\n\n| case |";
  for (const Column& c : columns()) {
    for (const auto& n : r.schemes) s += std::string(" ") + c.label + " " + n + " |";
  }
  s += "\n|---|";
  for (std::size_t i = 0; i < columns().size() * ns; ++i) s += "---:|";
  s += "\n";
  for (const auto& cr : r.cases) {
    s += "| " + cr.c.name + " |";
    for (const Column& c : columns()) {
      double best = std::numeric_limits<double>::infinity();
      std::size_t ranked_count = 0;
      for (const auto& m : cr.per_scheme) {
        if (const auto x = ranked(c, m)) {
          best = std::min(best, *x);
          ++ranked_count;
        }
      }
      for (const auto& m : cr.per_scheme) {
        const auto x = ranked(c, m);
        const std::string text = cell(c, c.get(m));
        const bool is_best = ranked_count > 1 && std::isfinite(best) && x && std::isfinite(*x) &&
                             num(*x) == num(best);
        s += " " + (is_best ? "**" + text + "**" : text) + " |";
      }
    }
    s += "\n";
  }

  s += "\n## Cases\n\n";
  for (const auto& cr : r.cases) {
    s += "- `" + cr.c.name + "`: " + md_escape(cr.c.file.description) + "\n";
  }
  return s;
}

std::vector<std::size_t> worst_cases(const SuiteResult& r, std::size_t count) {
  std::vector<std::size_t> out;
  auto add = [&](std::size_t i) {
    if (out.size() < count && std::find(out.begin(), out.end(), i) == out.end()) out.push_back(i);
  };
  // "Never at rest" ranks above every swing.
  auto after_stop = [](const SuiteMetrics& m) {
    return std::isnan(m.swing_after_stop_mm) ? std::numeric_limits<double>::infinity()
                                             : m.swing_after_stop_mm;
  };
  using Metric = std::function<double(const SuiteMetrics&)>;
  const Metric by[] = {[](const SuiteMetrics& m) { return m.residual_swing_mm; }, after_stop};
  for (const Metric& metric : by) {
    for (std::size_t k = 0; k < r.schemes.size(); ++k) {
      std::size_t worst = 0;
      for (std::size_t i = 1; i < r.cases.size(); ++i) {
        if (metric(r.cases[i].per_scheme[k]) > metric(r.cases[worst].per_scheme[k])) worst = i;
      }
      if (!r.cases.empty()) add(worst);
    }
  }
  return out;
}

void write_text_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + path);
  std::fputs(text.c_str(), f);
  if (std::fclose(f) != 0) throw std::runtime_error("error writing " + path);
}

}  // namespace antisway::scenario
