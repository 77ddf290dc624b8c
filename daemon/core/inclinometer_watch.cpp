#include "daemon/core/inclinometer_watch.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::core {
namespace {

void require_positive(double value, const char* field) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("InclinometerWatchConfig.") + field +
                                " must be finite and > 0, got " + std::to_string(value));
  }
}

const InclinometerWatchConfig& checked(const InclinometerWatchConfig& c) {
  require_positive(c.frozen_after_s, "frozen_after_s");
  require_positive(c.frozen_velocity_change_mps, "frozen_velocity_change_mps");
  if (c.frozen_after_s > 1e9) {  // keeps the nanosecond conversion inside int64
    throw std::invalid_argument("InclinometerWatchConfig.frozen_after_s is too large: " +
                                std::to_string(c.frozen_after_s));
  }
  return c;
}

}  // namespace

InclinometerWatch::InclinometerWatch(const InclinometerWatchConfig& config)
    : config_(checked(config)),
      frozen_after_ns_(std::max<std::int64_t>(1, std::llround(config.frozen_after_s * 1e9))) {}

void InclinometerWatch::note_velocity(double v) {
  if (!std::isfinite(v)) return;
  if (!has_velocity_) {
    velocity_min_mps_ = velocity_max_mps_ = v;
    has_velocity_ = true;
    return;
  }
  velocity_min_mps_ = std::min(velocity_min_mps_, v);
  velocity_max_mps_ = std::max(velocity_max_mps_, v);
}

bool InclinometerWatch::update(std::int64_t now_ns, bool new_sample, double angle_rad,
                               double cart_velocity_mps) {
  if (!new_sample) {
    // Between samples: the velocity still counts towards the span of the current value.
    if (has_value_) note_velocity(cart_velocity_mps);
    return frozen_;
  }
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(angle_rad);
  if (!has_value_ || bits != value_bits_) {
    has_value_ = true;
    value_bits_ = bits;
    since_ns_ = last_sample_ns_ = now_ns;
    has_velocity_ = false;
    note_velocity(cart_velocity_mps);
    frozen_ = false;
    return frozen_;
  }
  last_sample_ns_ = now_ns;
  note_velocity(cart_velocity_mps);
  frozen_ = last_sample_ns_ - since_ns_ >= frozen_after_ns_ &&
            velocity_change_mps() >= config_.frozen_velocity_change_mps;
  return frozen_;
}

double InclinometerWatch::unchanged_for_s() const {
  return has_value_ ? static_cast<double>(last_sample_ns_ - since_ns_) * 1e-9 : 0.0;
}

double InclinometerWatch::velocity_change_mps() const {
  return has_velocity_ ? velocity_max_mps_ - velocity_min_mps_ : 0.0;
}

void InclinometerWatch::reset() {
  has_value_ = false;
  value_bits_ = 0;
  since_ns_ = last_sample_ns_ = 0;
  has_velocity_ = false;
  velocity_min_mps_ = velocity_max_mps_ = 0.0;
  frozen_ = false;
}

}  // namespace antisway::core
