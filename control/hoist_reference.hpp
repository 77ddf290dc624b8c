#pragma once
// The hoist's rope speed reference from the operator's up/down buttons: ramped at the hoist's
// acceleration limit to its speed limit, and held back near the soft limits so that it comes to
// rest at them (the hook's end positions) instead of driving into the drive's own end stops.
// Near a limit the speed towards it is at most sqrt(2 * kBrakingShare * a * d), d the rope left
// to the limit by the measured length: the ramp (a) follows that braking curve (kBrakingShare * a)
// from any speed, whatever the measurement's small lag. At or beyond a limit the reference
// towards it is 0; away from it the operator drives as usual. Rope speed > 0 pays out (lowers:
// the rope grows). Pure: no I/O, clocks or allocation.

#include <cstdint>

namespace antisway::control {

enum class HoistCommand : std::int8_t { kUp = -1, kNone = 0, kDown = 1 };

enum class HoistLimit : std::uint8_t {
  kNone,
  kUpper,  // the shortest rope (rope_length_min_m): the hook at its top
  kLower,  // the longest rope (rope_length_max_m)
};

const char* to_string(HoistLimit limit);

struct HoistReferenceConfig {
  double rope_length_min_m = 0.5;
  double rope_length_max_m = 10.0;
  double speed_max_mps = 0.5;
  double acceleration_max_mps2 = 0.5;
  double period_s = 0.001;
};

class HoistReference {
 public:
  // The braking curve's share of acceleration_max_mps2 (the ramp's margin to follow it).
  static constexpr double kBrakingShare = 0.9;
  // Closer than this to a limit counts as at it (no creeping the last millimetre).
  static constexpr double kAtLimitM = 0.001;

  // Throws std::invalid_argument naming the field that is non-finite or out of range.
  explicit HoistReference(const HoistReferenceConfig& config);

  // `periods` periods (a late tick catches up) of the operator's command at the measured rope
  // length; returns the new rope speed reference. A non-finite length stops the ramp towards 0.
  double step(HoistCommand command, double rope_length_m, int periods = 1);

  double speed_mps() const { return speed_mps_; }
  // The soft limit holding the reference back on the last step (kNone: none).
  HoistLimit limit() const { return limit_; }
  // The reference to 0 at once (a fault: the drive's brake holds).
  void reset();
  const HoistReferenceConfig& config() const { return config_; }

 private:
  HoistReferenceConfig config_;
  double speed_mps_ = 0.0;
  HoistLimit limit_ = HoistLimit::kNone;
};

}  // namespace antisway::control
