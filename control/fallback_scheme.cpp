#include "control/fallback_scheme.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "control/pendulum_mode.hpp"
#include "control/rope_shaper.hpp"

namespace antisway::control {
namespace {

const FallbackConfig& checked(const FallbackConfig& fb) {
  if (!std::isfinite(fb.acceleration_mps2) || fb.acceleration_mps2 <= 0.0) {
    throw std::invalid_argument("FallbackConfig.acceleration_mps2 must be finite and > 0, got " +
                                std::to_string(fb.acceleration_mps2));
  }
  return fb;
}

const SchemeConfig& checked(const SchemeConfig& c) {
  const Limits& l = c.mpc.limits;
  if (!std::isfinite(l.cart_velocity_min_mps) || !std::isfinite(l.cart_velocity_max_mps) ||
      !(l.cart_velocity_min_mps < l.cart_velocity_max_mps)) {
    throw std::invalid_argument(
        "FallbackScheme: mpc.limits.cart_velocity_min_mps must be finite and below "
        "cart_velocity_max_mps, got " +
        std::to_string(l.cart_velocity_min_mps) + " and " +
        std::to_string(l.cart_velocity_max_mps));
  }
  return c;
}

double finite_or(double value, double otherwise) {
  return std::isfinite(value) ? value : otherwise;
}

}  // namespace

FallbackScheme::FallbackScheme(const SchemeConfig& scheme, const FallbackConfig& fb)
    : config_(checked(scheme)),
      fallback_(checked(fb)),
      max_step_mps_(fb.acceleration_mps2 * scheme.pid.period_s),
      pid_(scheme.pid),
      shaper_(make_rope_shaper(scheme.mpc.model, scheme.pid.period_s, scheme.longest_rope_m)),
      rope_length_m_(scheme.mpc.model.rope_length_m) {}

bool FallbackScheme::retune_rope(double rope_length_m) {
  if (!std::isfinite(rope_length_m) || rope_length_m <= 0.0) return false;
  CraneParams model = config_.mpc.model;
  model.rope_length_m = rope_length_m;
  const PendulumMode m = pendulum_mode(model);
  if (!shaper_.retune(m.natural_frequency_rad_s, m.damping_ratio, limited_mps_)) return false;
  rope_length_m_ = rope_length_m;
  return true;
}

bool FallbackScheme::follow_rope(double rope_length_m) {
  if (!control::follow_rope(shaper_, config_.mpc.model, rope_length_m)) return false;
  rope_length_m_ = rope_length_m;
  return true;
}

SolveStatus FallbackScheme::plan(const State&, double, MpcPlan& out) {
  out = MpcPlan{};
  return SolveStatus::kNotSolved;
}

// The same Coulomb compensation as the other PID schemes (controller_scheme.cpp): linear inside
// the band so that a reference near zero does not chatter between +F and -F.
TickOutput FallbackScheme::tick(const State& x, double w, const MpcPlan&, int) {
  const Limits& l = config_.mpc.limits;
  const double target =
      std::clamp(finite_or(w, 0.0), l.cart_velocity_min_mps, l.cart_velocity_max_mps);
  limited_mps_ += std::clamp(target - limited_mps_, -max_step_mps_, max_step_mps_);
  const double v_ref = shaper_.update(limited_mps_);
  const double ff = control::friction_feedforward(config_, v_ref);
  if (prime_pid_) {
    // Primed with this tick's own reference and measurement, so the update below reproduces the
    // engage force exactly. Without a usable measurement the priming waits for the next tick.
    if (!std::isfinite(x[kCartVel])) {
      const double held = finite_or(engage_force_n_, ff);
      return {std::clamp(held, config_.pid.output_min, config_.pid.output_max), ff, v_ref};
    }
    pid_.reset(v_ref, x[kCartVel], finite_or(engage_force_n_, ff), ff);
    prime_pid_ = false;
  }
  return {pid_.update(v_ref, x[kCartVel], ff), ff, v_ref};
}

void FallbackScheme::reset(const State& x) {
  limited_mps_ = 0.0;
  shaper_.reset(0.0);
  pid_.reset(0.0, x[kCartVel]);
  prime_pid_ = false;
}

void FallbackScheme::engage(const State& x, double velocity_reference_mps, double force_n) {
  const double v = finite_or(velocity_reference_mps, finite_or(x[kCartVel], 0.0));
  limited_mps_ = v;
  shaper_.reset(v);
  engage_force_n_ = force_n;
  prime_pid_ = true;
}

}  // namespace antisway::control
