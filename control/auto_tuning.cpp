#include "control/auto_tuning.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "control/mpc.hpp"

namespace antisway::control {
namespace {

double positive(double v, const char* what) {
  if (!std::isfinite(v) || v <= 0.0) {
    throw std::invalid_argument(std::string("auto tuning: ") + what +
                                " must be finite and > 0, got " + std::to_string(v));
  }
  return v;
}

}  // namespace

AutoTuning auto_tune(const AutoTuningInput& in, const AutoTuningRule& rule) {
  const double total_mass = positive(in.model.cart_mass_kg, "model.cart_mass_kg") +
                            positive(in.model.payload_mass_kg, "model.payload_mass_kg");
  const double l = positive(in.model.rope_length_m, "model.rope_length_m");
  const double g = positive(in.model.gravity_mps2, "model.gravity_mps2");
  const double alpha = positive(in.reference_speed_mps, "reference.speed_mps");
  const double t_pid = positive(in.pid_period_s, "pid.period_s");
  const double t_mpc = positive(in.mpc_period_s, "mpc.period_s");
  const double f_max = positive(std::min(in.limits.force_max_n, -in.limits.force_min_n),
                                "the force limit min(force_max_n, -force_min_n)");

  AutoTuning t;
  const double wc = rule.bandwidth_periods / t_pid;
  const double wn = std::sqrt(g / l);
  t.antisway_bandwidth_rad_s = std::min({rule.bandwidth_pendulum_ratio * wn,
                                         f_max / (total_mass * rule.saturation_speed_share * alpha),
                                         rule.sampling_share * 2.0 * std::numbers::pi / t_pid});
  t.antisway_kp = total_mass * t.antisway_bandwidth_rad_s;
  t.antisway_ti_s = rule.ti_wc / t.antisway_bandwidth_rad_s;
  t.kp = total_mass * wc;
  t.ti_s = rule.ti_wc / wc;
  t.td_s = rule.td_wc / wc;
  t.derivative_filter_n = rule.derivative_filter_n;

  const double horizon_rope_m =
      std::isfinite(in.longest_rope_m) ? std::max(l, in.longest_rope_m) : l;
  const double pendulum_period_s = 2.0 * std::numbers::pi * std::sqrt(horizon_rope_m / g);
  // The small tolerance keeps an exact multiple (T_n = 100 T_mpc) at 100, not 101.
  t.prediction_horizon = std::max(
      1, static_cast<int>(std::ceil(rule.horizon_periods * pendulum_period_s / t_mpc - 1e-9)));
  const int nc_max = std::min(t.prediction_horizon, kMaxControlHorizon);
  t.control_horizon = std::clamp(
      static_cast<int>(std::lround(rule.control_horizon_share * t.prediction_horizon)), 1, nc_max);

  t.weight_sway_rate = rule.sway_rate_weight * l * l;
  t.weight_force = rule.force_weight * (alpha / f_max) * (alpha / f_max);

  t.force_noise_n = rule.force_noise_share * f_max;
  t.force_drift_n_per_sqrt_s = rule.force_drift_share * f_max;
  return t;
}

}  // namespace antisway::control
