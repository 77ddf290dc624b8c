#pragma once
// Hoist drive units <-> rope length: the hoist's motor winds the rope on a drum through a gear,
// and the hook hangs in `reeving` falls (the hook moves 1/reeving of the rope the drum pays
// out). The pendulum length the controller needs is the rope length from the trolley to the
// load's centre of mass; it is known at one drive position (the reference, set at commissioning:
// measure the length with the hook at a known position) and follows the encoder from there:
//   l = rope_length_at_reference_m + sign * (position - reference_position) / increments_per_metre
//   increments_per_metre = increments_per_motor_revolution * gear_ratio * reeving
//                          / (pi * drum_diameter_m)          (when not given directly)
// sign = +1 when the drive's positive direction pays the rope out (lowers: l grows), -1 with
// invert_direction. Velocity actual 0x606C and target velocity 0x60FF are in increments/s (times
// velocity_unit_increments_per_s). Torque actual 0x6077 is per mille of the rated torque 0x6076;
// the hook force it holds is torque * gear_ratio * gear_efficiency * reeving / (drum_diameter_m
// / 2), positive lifting. Drive units are converted here, never in control/. Nothing allocates
// after construction.

#include <cstdint>

#include "drivers/devices/drive_scaling.hpp"

namespace antisway::drivers {

struct HoistDrumConfig {
  // Encoder increments per metre of hook travel; 0: derived from the drum as above.
  double increments_per_metre = 0.0;
  double increments_per_motor_revolution = 0.0;
  double gear_ratio = 1.0;       // motor revolutions per drum revolution (> 0)
  double drum_diameter_m = 0.0;  // rope centre to rope centre (> 0: needed for the torque too)
  int reeving = 1;               // falls the hook hangs in (1..16)
  double velocity_unit_increments_per_s = 1.0;
  double rated_torque_mnm = 0.0;  // 0x6076 (> 0)
  double gear_efficiency = 1.0;   // (0, 1]
  bool invert_direction = false;  // the drive's positive direction hoists (l shrinks)
  double rope_length_at_reference_m = 1.5;
  std::int32_t reference_position_increments = 0;
};

class HoistDrum {
 public:
  // Throws std::invalid_argument naming the field that is missing, non-finite or out of range.
  explicit HoistDrum(const HoistDrumConfig& config);

  double increments_per_metre() const { return increments_per_metre_; }
  double rope_length_m(std::int32_t position_increments) const;
  double rope_speed_mps(std::int32_t velocity_units) const;  // > 0: paying out (lowering)
  double hook_force_n(std::int16_t torque_per_mille) const;  // > 0: lifting
  // A rope speed as target velocity 0x60FF (saturating, NaN an error with value 0).
  Converted<std::int32_t> velocity_units(double rope_speed_mps) const;
  // The drive position at a rope length (for the soft limits the drive may hold itself).
  Converted<std::int32_t> position_increments(double rope_length_m) const;

  const HoistDrumConfig& config() const { return config_; }

 private:
  HoistDrumConfig config_;
  double increments_per_metre_ = 0.0;
  double sign_ = 1.0;
  double newton_per_per_mille_ = 0.0;
};

}  // namespace antisway::drivers
