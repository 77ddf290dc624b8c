#include "tools/scenario/suite_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>

namespace antisway::scenario {

namespace {

using Getter = std::function<std::optional<double>(const SuiteMetrics&)>;

struct Column {
  const char* key;    // suite.csv
  const char* label;  // suite.md
  Getter get;         // nullopt: not applicable (e.g. no MPC); NaN: "never" / undefined
};

const std::vector<Column>& columns() {
  static const std::vector<Column> c = {
      {"residual_swing_mm", "residual swing [mm]",
       [](const SuiteMetrics& m) { return m.residual_swing_mm; }},
      {"residual_swing_deg", "residual swing [deg]",
       [](const SuiteMetrics& m) { return m.residual_swing_deg; }},
      {"swing_after_stop_mm", "swing after stop [mm]",
       [](const SuiteMetrics& m) { return m.swing_after_stop_mm; }},
      {"settling_s", "settling [s]", [](const SuiteMetrics& m) { return m.settling_s; }},
      {"peak_sway_deg", "peak sway driving [deg]",
       [](const SuiteMetrics& m) { return m.peak_sway_deg; }},
      {"rms_speed_error_pct", "RMS speed error [% of alpha]",
       [](const SuiteMetrics& m) { return m.rms_speed_error_pct; }},
      {"chatter_per_s", "force chatter [1/s]",
       [](const SuiteMetrics& m) { return m.chatter_per_s; }},
      {"solve_us_median", "MPC solve median [us]",
       [](const SuiteMetrics& m) { return m.solve_us_median; }},
      {"solve_us_p99", "MPC solve p99 [us]", [](const SuiteMetrics& m) { return m.solve_us_p99; }},
      {"solve_us_max", "MPC solve max [us]", [](const SuiteMetrics& m) { return m.solve_us_max; }},
      {"solves_not_optimal", "MPC solves not optimal",
       [](const SuiteMetrics& m) -> std::optional<double> {
         if (!m.solve_us_median) return std::nullopt;
         return static_cast<double>(m.solves_not_optimal);
       }},
  };
  return c;
}

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string cell(const std::optional<double>& v) {
  if (!v) return "–";
  if (std::isnan(*v)) return "never";
  return num(*v);
}

std::string csv_field(const std::optional<double>& v) {
  if (!v || std::isnan(*v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", *v);
  return b;
}

// Lower is better for every metric; NaN ("never", undefined) ranks last.
double rank_value(const std::optional<double>& v) {
  if (!v || std::isnan(*v)) return std::numeric_limits<double>::infinity();
  return *v;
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
                       t.rope_length_m, t.pendulum_period_s(), t.speed_mps, t.force_limit_n}) {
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
      std::optional<double> worst;
      std::string worst_case;
      for (const auto& cr : r.cases) {
        const auto x = c.get(cr.per_scheme[k]);
        if (!x) continue;
        v.push_back(rank_value(x));
        if (!worst || rank_value(x) > rank_value(worst)) {
          worst = x;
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
      row += " " + (std::isinf(med) ? std::string("never") : num(med)) + " | " + cell(worst) +
             " (" + worst_case + ") |";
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
      for (const auto& m : cr.per_scheme) best = std::min(best, rank_value(c.get(m)));
      std::size_t with_value = 0;
      for (const auto& m : cr.per_scheme) with_value += c.get(m).has_value() ? 1 : 0;
      for (const auto& m : cr.per_scheme) {
        const auto v = c.get(m);
        const std::string text = cell(v);
        const bool is_best =
            with_value > 1 && std::isfinite(best) && v && !std::isnan(*v) && num(*v) == num(best);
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
  auto swing = [&](std::size_t i, std::size_t k) {
    return r.cases[i].per_scheme[k].residual_swing_mm;
  };
  for (std::size_t k = 0; k < r.schemes.size(); ++k) {
    std::size_t worst = 0;
    for (std::size_t i = 1; i < r.cases.size(); ++i) {
      if (swing(i, k) > swing(worst, k)) worst = i;
    }
    if (!r.cases.empty()) add(worst);
  }
  std::vector<std::size_t> order(r.cases.size());
  std::iota(order.begin(), order.end(), 0);
  auto max_swing = [&](std::size_t i) {
    double m = 0.0;
    for (std::size_t k = 0; k < r.schemes.size(); ++k) m = std::max(m, swing(i, k));
    return m;
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return max_swing(a) > max_swing(b); });
  for (std::size_t i : order) add(i);
  return out;
}

void write_text_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + path);
  std::fputs(text.c_str(), f);
  if (std::fclose(f) != 0) throw std::runtime_error("error writing " + path);
}

}  // namespace antisway::scenario
