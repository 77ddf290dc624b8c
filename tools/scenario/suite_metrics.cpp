#include "tools/scenario/suite_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "tools/scenario/metrics.hpp"

namespace antisway::scenario {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double SuiteTimeline::last_release_s() const {
  double t = kNaN;
  for (const auto& p : presses) t = std::isnan(t) ? p.release_s : std::max(t, p.release_s);
  return t;
}

double SuiteTimeline::first_press_s() const {
  double t = kNaN;
  for (const auto& p : presses) t = std::isnan(t) ? p.press_s : std::min(t, p.press_s);
  return t;
}

double SuiteTimeline::pendulum_period_s() const {
  return 2.0 * std::numbers::pi * std::sqrt(rope_length_m / gravity_mps2);
}

double SuiteTimeline::cut_s() const {
  const double release = last_release_s();
  double cut = std::numeric_limits<double>::infinity();
  for (double s : push_starts_s) {
    if (s > release) cut = std::min(cut, s);
  }
  return cut;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) throw std::invalid_argument("percentile of an empty sample");
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  const std::size_t i =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(v.size())));
  return v[i - 1];
}

SuiteMetrics compute_suite_metrics(const std::vector<ctl::TraceRow>& tr, const SuiteTimeline& tl,
                                   const std::vector<double>& solve_us, int solves_not_optimal) {
  if (tr.empty()) throw std::invalid_argument("compute_suite_metrics: empty trace");
  SuiteMetrics m;
  m.rope_length_m = tl.rope_length_m;
  m.pendulum_period_s = tl.pendulum_period_s();
  const double release = std::isnan(tl.last_release_s()) ? tr.front().t_s : tl.last_release_s();
  const double first_press = std::isnan(tl.first_press_s()) ? tr.front().t_s : tl.first_press_s();
  const double cut = tl.cut_s();
  const double t_last = tr.back().t_s;

  // Residual swing.
  const double still = std::isnan(tl.rope_still_s) ? release : std::max(release, tl.rope_still_s);
  m.residual_from_s = still + tl.residual_delay_s;
  m.residual_to_s = std::min({m.residual_from_s + tl.pendulum_period_s(), cut, t_last});
  const double half_pp = half_peak_to_peak_theta_rad(tr, m.residual_from_s, m.residual_to_s);
  m.residual_swing_deg = half_pp * kDeg;
  m.residual_swing_mm = tl.rope_length_m * std::sin(half_pp) * 1000.0;
  if (!(m.residual_to_s > m.residual_from_s)) {
    // No window left (the trace ends before it starts): no figure rather than a swing of 0.
    m.residual_swing_deg = m.residual_swing_mm = kNaN;
  }

  // Swing after the stop: from the start of the final rest (the cart below at_rest_mps from then
  // until the cut or the end of the trace, at least at_rest_hold_s).
  double rest_from = kNaN;
  double last_t = release;
  for (const auto& r : tr) {
    if (r.t_s < release) continue;
    if (r.t_s >= cut) break;
    last_t = r.t_s;
    if (std::abs(r.cart_vel_mps) >= tl.at_rest_mps)
      rest_from = kNaN;
    else if (std::isnan(rest_from))
      rest_from = r.t_s;
  }
  m.stopped_s =
      !std::isnan(rest_from) && last_t - rest_from >= tl.at_rest_hold_s - 1e-9 ? rest_from : kNaN;
  m.swing_after_stop_mm = kNaN;
  m.stop_distance_m = kNaN;
  if (!std::isnan(m.stopped_s)) {
    double x_release = kNaN, x_rest = kNaN;
    for (const auto& r : tr) {
      if (r.t_s < release) continue;
      if (r.t_s >= cut) break;
      if (std::isnan(x_release)) x_release = r.cart_pos_m;
      x_rest = r.cart_pos_m;
    }
    m.stop_distance_m = std::abs(x_rest - x_release);
    const double from = std::max(m.stopped_s, still);
    const double to = std::min({from + tl.pendulum_period_s(), cut, t_last});
    m.swing_after_stop_mm =
        tl.rope_length_m * std::sin(half_peak_to_peak_theta_rad(tr, from, to)) * 1000.0;
  }

  // Settling: the last sample after the release (before the cut) where the cart moves or the load
  // swings; settled from the next sample on, if that lasts at_rest_hold_s.
  double settled_from = release;
  double end = release;
  for (const auto& r : tr) {
    if (r.t_s < release) continue;
    if (r.t_s >= cut) break;
    end = r.t_s;
    const bool quiet = std::abs(r.cart_vel_mps) < tl.at_rest_mps &&
                       tl.rope_length_m * std::abs(std::sin(r.theta_rad)) < tl.settled_swing_m;
    if (!quiet)
      settled_from = kNaN;
    else if (std::isnan(settled_from))
      settled_from = r.t_s;
  }
  m.settling_s = !std::isnan(settled_from) && end - settled_from >= tl.at_rest_hold_s - 1e-9
                     ? settled_from - release
                     : kNaN;

  // Peak sway while driving, speed error while held, chatter.
  double sq = 0.0;
  long n_sq = 0;
  double tv = 0.0;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    const ctl::TraceRow& r = tr[k];
    if (r.t_s >= first_press && r.t_s <= release) {
      m.peak_sway_deg = std::max(m.peak_sway_deg, std::abs(r.theta_rad) * kDeg);
    }
    const bool counted =
        std::any_of(tl.presses.begin(), tl.presses.end(), [&](const HeldInterval& p) {
          return r.t_s >= p.press_s + tl.skip_after_press_s && r.t_s < p.release_s;
        });
    if (counted) {
      sq += (r.payload_vel_mps - r.w_mps) * (r.payload_vel_mps - r.w_mps);
      ++n_sq;
    }
    if (k > 0) tv += std::abs(r.force_N - tr[k - 1].force_N);
  }
  m.rms_speed_error_pct =
      n_sq > 0 ? 100.0 * std::sqrt(sq / static_cast<double>(n_sq)) / tl.speed_mps : kNaN;
  const double duration = t_last - tr.front().t_s;
  m.chatter_per_s = duration > 0.0 ? tv / duration / tl.force_limit_n : 0.0;

  if (!solve_us.empty()) {
    m.solve_us_median = percentile(solve_us, 50.0);
    m.solve_us_p99 = percentile(solve_us, 99.0);
    m.solve_us_max = *std::max_element(solve_us.begin(), solve_us.end());
  }
  m.solves_not_optimal = solves_not_optimal;
  return m;
}

}  // namespace antisway::scenario
