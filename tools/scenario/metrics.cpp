#include "tools/scenario/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>

namespace antisway::scenario {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Cart travel from the release until |v| has stayed below at_rest_mps for at_rest_hold_s; searched
// before the disturbance so that its push is not counted. Without a rest, the travel until then.
double stop_distance(const std::vector<ctl::TraceRow>& tr, const MetricWindows& w) {
  const auto release = std::find_if(tr.begin(), tr.end(),
                                    [&](const ctl::TraceRow& r) { return r.t_s >= w.release_s; });
  if (release == tr.end()) return 0.0;
  double rest_start_t = NAN, rest_start_x = release->cart_pos_m;
  double last_x = release->cart_pos_m;
  for (auto it = release; it != tr.end() && it->t_s < w.disturbance_s; ++it) {
    last_x = it->cart_pos_m;
    if (std::abs(it->cart_vel_mps) < w.at_rest_mps) {
      if (std::isnan(rest_start_t)) {
        rest_start_t = it->t_s;
        rest_start_x = it->cart_pos_m;
      }
      if (it->t_s - rest_start_t >= w.at_rest_hold_s)
        return std::abs(rest_start_x - release->cart_pos_m);
    } else {
      rest_start_t = NAN;
    }
  }
  return std::abs(last_x - release->cart_pos_m);
}

}  // namespace

MetricWindows metric_windows(const sim::Timeline& timeline, double reference_speed_mps,
                             double duration_s) {
  MetricWindows w;
  w.speed_mps = reference_speed_mps;
  if (!timeline.buttons.empty()) {
    w.press_s = timeline.buttons.front().press_s;
    w.release_s = timeline.buttons.front().release_s;
  }
  if (!timeline.disturbances.empty()) w.disturbance_s = timeline.disturbances.front().start_s;
  w.tracking_from_s = w.press_s + 1.0;
  w.tracking_to_s = w.release_s;
  w.residual_from_s = w.release_s + 1.0;
  w.residual_to_s = w.disturbance_s;
  w.disturbance_residual_from_s = w.disturbance_s + 3.0;
  w.disturbance_residual_to_s = duration_s;
  return w;
}

double half_peak_to_peak_theta_rad(const std::vector<ctl::TraceRow>& tr, double from_s,
                                   double to_s) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& r : tr) {
    if (r.t_s >= from_s && r.t_s <= to_s) {
      lo = std::min(lo, r.theta_rad);
      hi = std::max(hi, r.theta_rad);
    }
  }
  return hi >= lo ? 0.5 * (hi - lo) : 0.0;
}

Metrics compute_metrics(const std::vector<ctl::TraceRow>& tr, const MetricWindows& w,
                        const std::vector<double>& solve_us) {
  if (tr.empty()) throw std::invalid_argument("compute_metrics: empty trace");
  Metrics m;
  double sq = 0.0;
  int n_sq = 0;
  double peak_vel = -INFINITY;
  m.rise_time_95_s = NAN;
  for (const auto& r : tr) {
    m.max_abs_theta_deg = std::max(m.max_abs_theta_deg, std::abs(r.theta_rad) * kDeg);
    m.peak_force_n = std::max(m.peak_force_n, std::abs(r.force_N));
    if (r.t_s >= w.press_s && r.t_s < w.release_s) {
      peak_vel = std::max(peak_vel, r.payload_vel_mps);
      if (std::isnan(m.rise_time_95_s) && r.payload_vel_mps >= 0.95 * w.speed_mps)
        m.rise_time_95_s = r.t_s - w.press_s;
    }
    if (r.t_s >= w.tracking_from_s && r.t_s < w.tracking_to_s) {
      sq += (r.payload_vel_mps - r.w_mps) * (r.payload_vel_mps - r.w_mps);
      ++n_sq;
    }
    if (r.t_s >= w.disturbance_s)
      m.disturbance_peak_dev_mps =
          std::max(m.disturbance_peak_dev_mps, std::abs(r.payload_vel_mps));
  }
  m.overshoot_pct = std::max(0.0, (peak_vel - w.speed_mps) / w.speed_mps * 100.0);
  m.rms_vel_error_mps = n_sq > 0 ? std::sqrt(sq / n_sq) : 0.0;
  m.residual_sway_deg = half_peak_to_peak_theta_rad(tr, w.residual_from_s, w.residual_to_s) * kDeg;
  m.disturbance_residual_sway_deg =
      half_peak_to_peak_theta_rad(tr, w.disturbance_residual_from_s, w.disturbance_residual_to_s) *
      kDeg;
  m.stop_distance_m = stop_distance(tr, w);
  if (!solve_us.empty()) {
    m.mpc_solve_us_median = median(solve_us);
    m.mpc_solve_us_max = *std::max_element(solve_us.begin(), solve_us.end());
  }
  return m;
}

std::string metrics_json(const Metrics& m, const RunLabel* label) {
  // Six significant digits, as the figures are quoted; not finite (a metric with no window) or
  // absent (no MPC) is null.
  const auto num = [](double v) -> nlohmann::ordered_json {
    if (!std::isfinite(v)) return nullptr;
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::strtod(b, nullptr);
  };
  const auto opt = [&](const std::optional<double>& v) -> nlohmann::ordered_json {
    return v ? num(*v) : nlohmann::ordered_json(nullptr);
  };
  nlohmann::ordered_json j;
  if (label != nullptr) {
    j["scheme"] = label->scheme;
    j["estimator"] = label->estimator ? "kalman" : "none";
  }
  j["max_abs_theta_deg"] = num(m.max_abs_theta_deg);
  j["residual_sway_deg"] = num(m.residual_sway_deg);
  j["overshoot_pct"] = num(m.overshoot_pct);
  j["rise_time_95_s"] = num(m.rise_time_95_s);
  j["rms_vel_error_mps"] = num(m.rms_vel_error_mps);
  j["disturbance_peak_dev_mps"] = num(m.disturbance_peak_dev_mps);
  j["disturbance_residual_sway_deg"] = num(m.disturbance_residual_sway_deg);
  j["stop_distance_m"] = num(m.stop_distance_m);
  j["peak_force_n"] = num(m.peak_force_n);
  j["mpc_solve_us_median"] = opt(m.mpc_solve_us_median);
  j["mpc_solve_us_max"] = opt(m.mpc_solve_us_max);
  return j.dump(2) + "\n";
}

void write_metrics_json(const std::string& path, const Metrics& m, const RunLabel* label) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write metrics file " + path);
  const std::string s = metrics_json(m, label);
  std::fputs(s.c_str(), f);
  if (std::fclose(f) != 0) throw std::runtime_error("error writing metrics file " + path);
}

}  // namespace antisway::scenario
