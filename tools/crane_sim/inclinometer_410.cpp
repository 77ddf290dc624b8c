#include "tools/crane_sim/inclinometer_410.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace antisway::crane_sim {

Inclinometer410::Inclinometer410(CanBus& bus, const InclinometerSettings& settings,
                                 const NodeIdentity& identity, const NodeCommSettings& comm)
    : SlaveNode(bus, settings.node, identity, comm) {
  const std::vector<std::int64_t> resolutions = {1, 10, 100, 1000};
  if (std::find(resolutions.begin(), resolutions.end(), settings.resolution_mdeg) ==
      resolutions.end()) {
    throw std::invalid_argument("inclinometer: resolution " +
                                std::to_string(settings.resolution_mdeg) +
                                " mdeg is not one of 1, 10, 100, 1000");
  }
  resolution_ = &od().add(0x6000, 0, OdType::kUnsigned16, OdAccess::kRw, settings.resolution_mdeg,
                          "resolution (0.001 deg)");
  resolution_->allowed = resolutions;
  slope_ = &od().add(0x6010, 0, OdType::kInteger16, OdAccess::kRo, 0, "slope long16");
  slope_->pdo_mappable = true;
  define_tpdo(1, {0x60100010});
  finish_setup();
}

void Inclinometer410::update(double theta_measured_rad) {
  if (frozen_) return;
  const double deg =
      out_of_range_ ? out_of_range_slope_deg_ : theta_measured_rad * 180.0 / std::numbers::pi;
  const double counts = std::round(deg / resolution_deg());
  slope_->value = static_cast<std::int64_t>(std::clamp(counts, -32768.0, 32767.0));
}

}  // namespace antisway::crane_sim
