#pragma once
// Drive units <-> SI for a cart driven by a motor through a gear and a wheel (or a pinion):
// position in encoder counts, velocity in counts/s (times a configurable unit), torque in per
// mille of the rated torque 0x6076 (mNm). Drive units are converted here, never in control/.
//
// SI -> drive conversions saturate at the target type's limits (never overflow an i16/i32),
// round to nearest, and report NaN input as an error result with value 0. Nothing here
// allocates after construction.

#include <cstdint>
#include <string>

namespace antisway::drivers {

struct DriveScalingConfig {
  // Encoder counts per metre of cart travel. When 0 it is derived from
  // counts_per_motor_revolution * gear_ratio / (2 pi wheel_radius_m).
  double counts_per_metre = 0.0;
  double counts_per_motor_revolution = 0.0;
  double gear_ratio = 1.0;      // motor revolutions per wheel revolution (> 0)
  double wheel_radius_m = 0.0;  // > 0: needed for force <-> torque in any case
  // One unit of velocity actual 0x606C / target velocity 0x60FF is this many counts/s.
  double velocity_unit_counts_per_s = 1.0;
  double rated_torque_mnm = 0.0;  // 0x6076 (> 0): 1000 per mille of torque
  // Gear efficiency, applied both ways (force = efficiency * torque * gear / radius).
  double gear_efficiency = 1.0;
  // True when the drive's positive direction moves the cart in the negative x direction.
  bool invert_direction = false;
};

enum class ConversionStatus : std::uint8_t { kOk, kSaturated, kNotANumber };

const char* to_string(ConversionStatus status);

template <typename T>
struct Converted {
  T value = 0;
  ConversionStatus status = ConversionStatus::kOk;
  bool ok() const { return status == ConversionStatus::kOk; }
};

// Saturating round-to-nearest of a double into an integer type.
Converted<std::int32_t> saturate_to_i32(double value);
Converted<std::int16_t> saturate_to_i16(double value);

class DriveScaling {
 public:
  // Throws std::invalid_argument naming the field that is missing, non-finite or not positive.
  explicit DriveScaling(const DriveScalingConfig& config);

  double counts_per_metre() const { return counts_per_metre_; }
  // Cart force for 1 per mille of rated torque.
  double newton_per_per_mille() const { return newton_per_per_mille_; }

  double position_m(std::int32_t counts) const { return sign_ * counts / counts_per_metre_; }
  double velocity_mps(std::int32_t velocity_units) const {
    return sign_ * velocity_units * velocity_unit_counts_per_s_ / counts_per_metre_;
  }
  double force_n(std::int16_t torque_per_mille) const {
    return sign_ * torque_per_mille * newton_per_per_mille_;
  }
  double motor_torque_nm(double force_n) const;

  Converted<std::int32_t> position_counts(double position_m) const;
  Converted<std::int32_t> velocity_units(double velocity_mps) const;
  Converted<std::int16_t> torque_per_mille(double force_n) const;
  // Speed limits as the drive's unsigned objects hold them, from a cart speed (its magnitude):
  // 0x607F max profile velocity in velocity units, 0x6080 max motor speed in motor rpm (CiA
  // 402 gives 0x6080 in rpm: cart speed / (2 pi wheel_radius_m) * gear_ratio * 60).
  Converted<std::uint32_t> speed_limit_units(double speed_mps) const;
  Converted<std::uint32_t> motor_speed_limit_rpm(double speed_mps) const;

  const DriveScalingConfig& config() const { return config_; }

 private:
  DriveScalingConfig config_;
  double counts_per_metre_ = 0.0;
  double newton_per_per_mille_ = 0.0;
  double velocity_unit_counts_per_s_ = 1.0;
  double sign_ = 1.0;
};

}  // namespace antisway::drivers
