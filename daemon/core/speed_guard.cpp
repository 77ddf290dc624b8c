#include "daemon/core/speed_guard.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace antisway::core {

SpeedGuard::SpeedGuard(const SpeedGuardConfig& config) : config_(config) {
  if (!(config.velocity_min_mps < config.velocity_max_mps) ||
      !(config.force_min_n < config.force_max_n)) {
    throw std::invalid_argument("speed guard: the velocity and force limits need min < max");
  }
  if (!(config.margin_mps >= 0.0) || !(config.hold_s >= 0.0)) {
    throw std::invalid_argument("speed guard: margin and hold time must be >= 0");
  }
}

namespace {

double excess_mps(const SpeedGuardConfig& c, double velocity_mps) {
  return std::max(velocity_mps - (c.velocity_max_mps + c.margin_mps),
                  (c.velocity_min_mps - c.margin_mps) - velocity_mps);
}

}  // namespace

bool SpeedGuard::beyond_limit(double velocity_mps) const {
  return !std::isfinite(velocity_mps) || excess_mps(config_, velocity_mps) > 0.0;
}

bool SpeedGuard::too_fast_to_reset(double velocity_mps) const {
  return !std::isfinite(velocity_mps) || velocity_mps > config_.velocity_max_mps ||
         velocity_mps < config_.velocity_min_mps;
}

const char* SpeedGuard::check(std::int64_t now_ns, double velocity_mps, bool fresh) {
  if (!fresh || !std::isfinite(velocity_mps)) return nullptr;
  const double excess = excess_mps(config_, velocity_mps);
  if (excess <= 0.0) {
    over_ = false;
    return nullptr;
  }
  worst_excess_mps_ = std::max(worst_excess_mps_, excess);
  if (!over_) {
    over_ = true;
    over_since_ns_ = now_ns;
  }
  const double over_s = static_cast<double>(now_ns - over_since_ns_) * 1e-9;
  if (over_s + 1e-12 < config_.hold_s || reported_) return nullptr;
  reported_ = true;  // latched with the supervisor's fault until rearm()
  return "cart over speed (velocity actual beyond the limit + safety.overspeed_margin_mps)";
}

double SpeedGuard::clamp_velocity(double velocity_mps, bool& clamped) const {
  const double c = std::clamp(velocity_mps, config_.velocity_min_mps, config_.velocity_max_mps);
  clamped = c != velocity_mps;
  return c;
}

double SpeedGuard::clamp_force(double force_n, bool& clamped) const {
  const double c = std::clamp(force_n, config_.force_min_n, config_.force_max_n);
  clamped = c != force_n;
  return c;
}

}  // namespace antisway::core
