#include "control/pid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::control {
namespace {

void require(bool ok, const char* parameter, const std::string& why) {
  if (!ok) throw std::invalid_argument(std::string("PidConfig.") + parameter + ": " + why);
}

bool all_finite(double a, double b, double c) {
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

}  // namespace

Pid::Pid(const PidConfig& config) : config_(config) {
  const PidConfig& c = config_;
  require(std::isfinite(c.period_s) && c.period_s > 0.0, "period_s", "must be finite and > 0");
  require(std::isfinite(c.kp) && c.kp > 0.0, "kp", "must be finite and > 0");
  require(!std::isnan(c.ti_s), "ti_s", "must not be NaN (<= 0 or inf disables the integral)");
  require(std::isfinite(c.td_s) && c.td_s >= 0.0, "td_s", "must be finite and >= 0");
  require(std::isfinite(c.derivative_filter_n) && c.derivative_filter_n > 0.0,
          "derivative_filter_n", "must be finite and > 0");
  require(!std::isnan(c.output_min), "output_min", "must not be NaN");
  require(!std::isnan(c.output_max), "output_max", "must not be NaN");
  require(c.output_min < c.output_max, "output_min",
          "must be below output_max (" + std::to_string(c.output_min) +
              " >= " + std::to_string(c.output_max) + ")");
  require(std::isfinite(c.tracking_time_s), "tracking_time_s",
          "must be finite (<= 0 picks sqrt(Ti*Td))");

  integral_enabled_ = c.ti_s > 0.0 && std::isfinite(c.ti_s);
  if (integral_enabled_) {
    integral_gain_ = c.kp * c.period_s / c.ti_s;
    double tt = c.tracking_time_s;
    if (tt <= 0.0) tt = c.td_s > 0.0 ? std::sqrt(c.ti_s * c.td_s) : c.ti_s;
    // Ts/Tt > 1 would overshoot the correction and, above 2, diverge under saturation.
    tracking_time_s_ = std::max(tt, c.period_s);
    tracking_gain_ = c.period_s / tracking_time_s_;
  }
  const double denom = c.td_s + c.derivative_filter_n * c.period_s;
  derivative_pole_ = c.td_s / denom;
  derivative_gain_ = c.kp * c.td_s * c.derivative_filter_n / denom;
}

void Pid::reset(double setpoint, double measured, double current_output_n, double feedforward_n) {
  const double error = setpoint - measured;
  prev_error_ = error;
  prev_measured_ = measured;
  d_ = 0.0;
  p_ = config_.kp * error;
  // Aim at the output the saturation can actually deliver, so the start is not already wound up.
  const double target = std::clamp(current_output_n, config_.output_min, config_.output_max);
  integrator_ = target - feedforward_n - p_;
  i_ = integrator_;
  last_output_ = target;
  saturated_ = false;
  rejected_ = false;
  started_ = true;
}

double Pid::update(double setpoint, double measured, double feedforward_n) {
  if (!all_finite(setpoint, measured, feedforward_n)) {
    rejected_ = true;
    return last_output_;
  }
  rejected_ = false;
  const double error = setpoint - measured;
  if (!started_) {
    prev_error_ = error;  // no history yet: no derivative kick
    prev_measured_ = measured;
    integrator_ = 0.0;
    d_ = 0.0;
    started_ = true;
  }

  p_ = config_.kp * error;
  const double change =
      config_.derivative_on_measurement ? -(measured - prev_measured_) : error - prev_error_;
  d_ = derivative_pole_ * d_ + derivative_gain_ * change;

  i_ = integrator_;
  const double unsaturated = feedforward_n + p_ + i_ + d_;
  const double output = std::clamp(unsaturated, config_.output_min, config_.output_max);
  saturated_ = output != unsaturated;

  if (integral_enabled_) {
    integrator_ += integral_gain_ * error + tracking_gain_ * (output - unsaturated);
  }
  prev_error_ = error;
  prev_measured_ = measured;
  last_output_ = output;
  return output;
}

}  // namespace antisway::control
