#pragma once
// The simulated CiA 410 inclinometer (node 2 by default) on the payload rope.
//
// Objects: 0x6000 resolution u16 rw in 0.001 degree, one of 1, 10, 100, 1000 (default 10:
// 0.01 degree); 0x6010 slope long16 i16 ro (TPDO), the rope angle theta in units of the
// resolution, positive in the plant's theta direction, saturated at the int16 limits.
// Default TPDO1 0x180+id: slope, synchronous (type 1).
//
// The reading comes from the sensor chain (noise, delay) and is quantised here to the current
// resolution (quantisation commutes with the pure delay, so the order does not matter). A
// frozen sensor (fault injection) keeps reporting its last value; one out of range (fault
// injection) reports a fixed slope beyond its range; frozen wins when both are set.

#include <cstdint>

#include "tools/crane_sim/slave_side.hpp"

namespace antisway::crane_sim {

struct InclinometerSettings {
  NodeId node = 2;
  std::uint16_t resolution_mdeg = 10;
};

class Inclinometer410 final : public SlaveNode {
 public:
  // Throws std::invalid_argument for a resolution other than 1, 10, 100, 1000.
  Inclinometer410(CanBus& bus, const InclinometerSettings& settings, const NodeIdentity& identity,
                  const NodeCommSettings& comm);

  // The measured angle for this period.
  void update(double theta_measured_rad);
  void set_frozen(bool frozen) { frozen_ = frozen; }
  bool frozen() const { return frozen_; }
  // Fault injection: the slope reads `slope_deg` (quantised, saturated at the int16 limits)
  // whatever the rope does, as a sensor past the end of its measuring range reports.
  void set_out_of_range(bool active, double slope_deg = 90.0) {
    out_of_range_ = active;
    out_of_range_slope_deg_ = slope_deg;
  }
  bool out_of_range() const { return out_of_range_; }
  std::int16_t slope() const { return static_cast<std::int16_t>(slope_->value); }
  double resolution_deg() const { return static_cast<double>(resolution_->value) * 1e-3; }

 private:
  OdEntry* resolution_ = nullptr;
  OdEntry* slope_ = nullptr;
  bool frozen_ = false;
  bool out_of_range_ = false;
  double out_of_range_slope_deg_ = 90.0;
};

}  // namespace antisway::crane_sim
