#include "control/hoist_reference.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::control {

const char* to_string(HoistLimit limit) {
  switch (limit) {
    case HoistLimit::kNone:
      return "none";
    case HoistLimit::kUpper:
      return "upper soft limit (rope_length_min_m)";
    case HoistLimit::kLower:
      return "lower soft limit (rope_length_max_m)";
  }
  return "unknown hoist limit";
}

namespace {
void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string("hoist reference: ") + field + " " + what);
}

const HoistReferenceConfig& checked(const HoistReferenceConfig& c) {
  require(std::isfinite(c.rope_length_min_m) && c.rope_length_min_m > 0.0, "rope_length_min_m",
          "must be > 0");
  require(std::isfinite(c.rope_length_max_m) && c.rope_length_max_m > c.rope_length_min_m,
          "rope_length_max_m", "must exceed rope_length_min_m");
  require(std::isfinite(c.speed_max_mps) && c.speed_max_mps > 0.0, "speed_max_mps", "must be > 0");
  require(std::isfinite(c.acceleration_max_mps2) && c.acceleration_max_mps2 > 0.0,
          "acceleration_max_mps2", "must be > 0");
  require(std::isfinite(c.period_s) && c.period_s > 0.0, "period_s", "must be > 0");
  return c;
}
}  // namespace

HoistReference::HoistReference(const HoistReferenceConfig& config) : config_(checked(config)) {}

void HoistReference::reset() {
  speed_mps_ = 0.0;
  limit_ = HoistLimit::kNone;
}

double HoistReference::step(HoistCommand command, double rope_length_m, int periods) {
  const double a = config_.acceleration_max_mps2;
  const double dv = a * config_.period_s * std::max(1, periods);
  double target = static_cast<double>(command) * config_.speed_max_mps;
  limit_ = HoistLimit::kNone;
  if (!std::isfinite(rope_length_m)) {
    target = 0.0;
  } else {
    // The fastest speed from which the braking curve still stops at the limit.
    auto allowed = [&](double distance_m) {
      return distance_m <= kAtLimitM ? 0.0 : std::sqrt(2.0 * kBrakingShare * a * distance_m);
    };
    const double up_allowed = allowed(rope_length_m - config_.rope_length_min_m);
    const double down_allowed = allowed(config_.rope_length_max_m - rope_length_m);
    if (target < -up_allowed) {
      target = -up_allowed;
      limit_ = HoistLimit::kUpper;
    }
    if (target > down_allowed) {
      target = down_allowed;
      limit_ = HoistLimit::kLower;
    }
  }
  speed_mps_ = std::clamp(target, speed_mps_ - dv, speed_mps_ + dv);
  return speed_mps_;
}

}  // namespace antisway::control
