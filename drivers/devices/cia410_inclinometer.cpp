#include "drivers/devices/cia410_inclinometer.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace antisway::drivers {

canopen::PdoMapping cia410_tpdo1_mapping() {
  return canopen::PdoMapping{canopen::PdoEntry::i16(0x6010, 0)};
}

const char* to_string(InclinometerStatus status) {
  switch (status) {
    case InclinometerStatus::kOk:
      return "ok";
    case InclinometerStatus::kNoData:
      return "no slope received yet";
    case InclinometerStatus::kStale:
      return "slope is stale";
    case InclinometerStatus::kOutOfRange:
      return "slope out of range";
  }
  return "unknown inclinometer status";
}

namespace {
const Cia410InclinometerConfig& checked(const Cia410InclinometerConfig& c) {
  if (!canopen::is_valid_node_id(c.node)) {
    throw std::invalid_argument("CiA 410 inclinometer: node id " + std::to_string(c.node) +
                                " is outside 1..127");
  }
  if (c.stale_after_ns == 0) {
    throw std::invalid_argument("CiA 410 inclinometer: stale_after_ns must be > 0");
  }
  if (!(c.max_abs_angle_rad > 0.0) || !std::isfinite(c.max_abs_angle_rad)) {
    throw std::invalid_argument("CiA 410 inclinometer: max_abs_angle_rad must be finite and > 0");
  }
  if (!std::isfinite(c.mounting_offset_rad)) {
    throw std::invalid_argument("CiA 410 inclinometer: mounting_offset_rad must be finite");
  }
  return c;
}
}  // namespace

Cia410Inclinometer::Cia410Inclinometer(const Cia410InclinometerConfig& config)
    : config_(checked(config)),
      cob_id_(config.tpdo1_cob_id ? config.tpdo1_cob_id : canopen::tpdo_cob_id(1, config.node)),
      mapping_(cia410_tpdo1_mapping()),
      age_(config.stale_after_ns, config.sync_period_ns) {
  set_resolution(config.resolution_millideg);
}

void Cia410Inclinometer::set_resolution(std::uint16_t resolution_millideg) {
  if (resolution_millideg == 0) {
    throw std::invalid_argument(
        "CiA 410 inclinometer: resolution (object 0x6000) must be > 0 (unit 0.001 deg)");
  }
  config_.resolution_millideg = resolution_millideg;
  rad_per_count_ = resolution_millideg * 1e-3 * std::numbers::pi / 180.0;
}

double Cia410Inclinometer::angle_rad(std::int16_t raw) const {
  const double sign = config_.invert_sign ? -1.0 : 1.0;
  return sign * raw * rad_per_count_ - config_.mounting_offset_rad;
}

InclinometerFrameStatus Cia410Inclinometer::on_frame(const CanFrame& frame, std::uint64_t now_ns) {
  if (frame.extended || frame.id != cob_id_) return InclinometerFrameStatus::kNotForThisDevice;
  std::array<std::int64_t, 1> v{};
  if (canopen::decode_pdo(mapping_, frame, v) != canopen::PdoStatus::kOk) {
    ++malformed_frames_;
    return InclinometerFrameStatus::kMalformed;
  }
  raw_ = static_cast<std::int16_t>(v[0]);
  age_.arrived(frame.timestamp_ns ? frame.timestamp_ns : now_ns);
  return InclinometerFrameStatus::kSlope;
}

InclinometerReading Cia410Inclinometer::read(std::uint64_t now_ns) const {
  InclinometerReading r;
  if (!age_.has_value()) return r;
  r.raw = raw_;
  r.time_ns = age_.time_ns();
  r.angle_rad = angle_rad(raw_);
  if (age_.stale(now_ns)) {
    r.status = InclinometerStatus::kStale;
  } else if (std::abs(r.angle_rad) > config_.max_abs_angle_rad) {
    r.status = InclinometerStatus::kOutOfRange;
  } else {
    r.status = InclinometerStatus::kOk;
  }
  return r;
}

}  // namespace antisway::drivers
