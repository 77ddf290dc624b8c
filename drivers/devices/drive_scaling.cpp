#include "drivers/devices/drive_scaling.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace antisway::drivers {

namespace {

template <typename T>
Converted<T> saturate(double value) {
  if (std::isnan(value)) return {0, ConversionStatus::kNotANumber};
  constexpr double lo = std::numeric_limits<T>::min();
  constexpr double hi = std::numeric_limits<T>::max();
  const double r = std::nearbyint(value);
  if (r > hi) return {std::numeric_limits<T>::max(), ConversionStatus::kSaturated};
  if (r < lo) return {std::numeric_limits<T>::min(), ConversionStatus::kSaturated};
  return {static_cast<T>(r), ConversionStatus::kOk};
}

void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("drive scaling: ") + name +
                                " must be a finite number > 0, got " + std::to_string(value));
  }
}

}  // namespace

const char* to_string(ConversionStatus status) {
  switch (status) {
    case ConversionStatus::kOk:
      return "ok";
    case ConversionStatus::kSaturated:
      return "saturated at the drive type's limit";
    case ConversionStatus::kNotANumber:
      return "input is NaN";
  }
  return "unknown conversion status";
}

Converted<std::int32_t> saturate_to_i32(double value) { return saturate<std::int32_t>(value); }
Converted<std::int16_t> saturate_to_i16(double value) { return saturate<std::int16_t>(value); }

DriveScaling::DriveScaling(const DriveScalingConfig& config) : config_(config) {
  require_positive(config.gear_ratio, "gear_ratio");
  require_positive(config.wheel_radius_m, "wheel_radius_m");
  require_positive(config.rated_torque_mnm, "rated_torque_mnm (object 0x6076)");
  require_positive(config.velocity_unit_counts_per_s, "velocity_unit_counts_per_s");
  require_positive(config.gear_efficiency, "gear_efficiency");
  if (config.counts_per_metre != 0.0) {
    require_positive(config.counts_per_metre, "counts_per_metre");
    counts_per_metre_ = config.counts_per_metre;
  } else {
    if (config.counts_per_motor_revolution == 0.0) {
      throw std::invalid_argument(
          "drive scaling: give counts_per_metre, or counts_per_motor_revolution with gear_ratio "
          "and wheel_radius_m");
    }
    require_positive(config.counts_per_motor_revolution, "counts_per_motor_revolution");
    counts_per_metre_ = config.counts_per_motor_revolution * config.gear_ratio /
                        (2.0 * std::numbers::pi * config.wheel_radius_m);
  }
  // 1 per mille = rated/1000 mNm = rated * 1e-6 Nm at the motor.
  newton_per_per_mille_ = config.rated_torque_mnm * 1e-6 * config.gear_ratio *
                          config.gear_efficiency / config.wheel_radius_m;
  velocity_unit_counts_per_s_ = config.velocity_unit_counts_per_s;
  sign_ = config.invert_direction ? -1.0 : 1.0;
}

double DriveScaling::motor_torque_nm(double force_n) const {
  return sign_ * force_n * config_.wheel_radius_m / (config_.gear_ratio * config_.gear_efficiency);
}

Converted<std::int32_t> DriveScaling::position_counts(double position_m) const {
  return saturate<std::int32_t>(sign_ * position_m * counts_per_metre_);
}

Converted<std::int32_t> DriveScaling::velocity_units(double velocity_mps) const {
  return saturate<std::int32_t>(sign_ * velocity_mps * counts_per_metre_ /
                                velocity_unit_counts_per_s_);
}

Converted<std::int16_t> DriveScaling::torque_per_mille(double force_n) const {
  return saturate<std::int16_t>(sign_ * force_n / newton_per_per_mille_);
}

Converted<std::uint32_t> DriveScaling::speed_limit_units(double speed_mps) const {
  return saturate<std::uint32_t>(std::abs(speed_mps) * counts_per_metre_ /
                                 velocity_unit_counts_per_s_);
}

Converted<std::uint32_t> DriveScaling::motor_speed_limit_rpm(double speed_mps) const {
  return saturate<std::uint32_t>(std::abs(speed_mps) * config_.gear_ratio * 60.0 /
                                 (2.0 * std::numbers::pi * config_.wheel_radius_m));
}

}  // namespace antisway::drivers
