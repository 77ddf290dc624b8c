#include "drivers/devices/hoist_drum.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace antisway::drivers {

namespace {

void require_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("hoist drum: ") + name +
                                " must be a finite number > 0, got " + std::to_string(value));
  }
}

}  // namespace

HoistDrum::HoistDrum(const HoistDrumConfig& c) : config_(c) {
  require_positive(c.gear_ratio, "gear_ratio");
  require_positive(c.drum_diameter_m, "drum_diameter_m");
  require_positive(c.velocity_unit_increments_per_s, "velocity_unit_increments_per_s");
  require_positive(c.rated_torque_mnm, "rated_torque_mnm (object 0x6076)");
  require_positive(c.rope_length_at_reference_m, "rope_length_at_reference_m");
  if (!(c.gear_efficiency > 0.0 && c.gear_efficiency <= 1.0)) {
    throw std::invalid_argument("hoist drum: gear_efficiency must be in (0, 1], got " +
                                std::to_string(c.gear_efficiency));
  }
  if (c.reeving < 1 || c.reeving > 16) {
    throw std::invalid_argument("hoist drum: reeving must be 1..16 falls, got " +
                                std::to_string(c.reeving));
  }
  if (c.increments_per_metre != 0.0) {
    require_positive(c.increments_per_metre, "increments_per_metre");
    increments_per_metre_ = c.increments_per_metre;
  } else {
    if (c.increments_per_motor_revolution == 0.0) {
      throw std::invalid_argument(
          "hoist drum: give increments_per_metre, or increments_per_motor_revolution with "
          "gear_ratio, drum_diameter_m and reeving");
    }
    require_positive(c.increments_per_motor_revolution, "increments_per_motor_revolution");
    increments_per_metre_ = c.increments_per_motor_revolution * c.gear_ratio * c.reeving /
                            (std::numbers::pi * c.drum_diameter_m);
  }
  sign_ = c.invert_direction ? -1.0 : 1.0;
  // 1 per mille of the rated torque at the motor, through the gear to the drum's rope radius,
  // times the falls.
  newton_per_per_mille_ = 1e-3 * c.rated_torque_mnm * 1e-3 * c.gear_ratio * c.gear_efficiency *
                          c.reeving / (0.5 * c.drum_diameter_m);
}

double HoistDrum::rope_length_m(std::int32_t position_increments) const {
  const double from_reference = static_cast<double>(position_increments) -
                                static_cast<double>(config_.reference_position_increments);
  return config_.rope_length_at_reference_m + sign_ * from_reference / increments_per_metre_;
}

double HoistDrum::rope_speed_mps(std::int32_t velocity_units) const {
  return sign_ * velocity_units * config_.velocity_unit_increments_per_s / increments_per_metre_;
}

double HoistDrum::hook_force_n(std::int16_t torque_per_mille) const {
  // Positive torque pays out (the drive's positive direction); the force holding the load
  // against gravity is lifting, the opposite sense.
  return -sign_ * torque_per_mille * newton_per_per_mille_;
}

Converted<std::int32_t> HoistDrum::velocity_units(double rope_speed_mps) const {
  return saturate_to_i32(sign_ * rope_speed_mps * increments_per_metre_ /
                         config_.velocity_unit_increments_per_s);
}

Converted<std::int32_t> HoistDrum::position_increments(double rope_length_m) const {
  return saturate_to_i32(static_cast<double>(config_.reference_position_increments) +
                         sign_ * (rope_length_m - config_.rope_length_at_reference_m) *
                             increments_per_metre_);
}

}  // namespace antisway::drivers
