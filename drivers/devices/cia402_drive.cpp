#include "drivers/devices/cia402_drive.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace antisway::drivers {

using canopen::PdoEntry;
using canopen::PdoMapping;
using canopen::PdoStatus;

PdoMapping cia402_tpdo1_mapping() {
  return PdoMapping{PdoEntry::u16(0x6041, 0), PdoEntry::i32(0x606C, 0)};
}
PdoMapping cia402_tpdo2_mapping() {
  return PdoMapping{PdoEntry::i32(0x6064, 0), PdoEntry::i16(0x6077, 0)};
}
PdoMapping cia402_rpdo1_mapping(cia402::Mode mode) {
  if (mode == cia402::Mode::kCyclicSynchronousTorque) {
    return PdoMapping{PdoEntry::u16(0x6040, 0), PdoEntry::i16(0x6071, 0)};
  }
  return PdoMapping{PdoEntry::u16(0x6040, 0), PdoEntry::i32(0x60FF, 0), PdoEntry::i16(0x60B2, 0)};
}

const char* to_string(DriveFrameStatus status) {
  switch (status) {
    case DriveFrameStatus::kNotForThisDrive:
      return "not for this drive";
    case DriveFrameStatus::kTpdo1:
      return "TPDO1";
    case DriveFrameStatus::kTpdo2:
      return "TPDO2";
    case DriveFrameStatus::kMalformed:
      return "malformed drive TPDO";
  }
  return "unknown drive frame status";
}

const char* to_string(CommandStatus status) {
  switch (status) {
    case CommandStatus::kOk:
      return "ok";
    case CommandStatus::kSaturated:
      return "set-point saturated";
    case CommandStatus::kNotANumber:
      return "set-point is NaN";
  }
  return "unknown command status";
}

namespace {
void check_config(const Cia402DriveConfig& c) {
  if (!canopen::is_valid_node_id(c.node)) {
    throw std::invalid_argument("CiA 402 drive: node id " + std::to_string(c.node) +
                                " is outside 1..127");
  }
  if (c.mode != cia402::Mode::kCyclicSynchronousTorque &&
      c.mode != cia402::Mode::kCyclicSynchronousVelocity) {
    throw std::invalid_argument("CiA 402 drive: mode of operation " +
                                std::to_string(static_cast<int>(c.mode)) +
                                " is not supported (9 = CSV, 10 = CST)");
  }
}
}  // namespace

Cia402Drive::Cia402Drive(const Cia402DriveConfig& config)
    : config_((check_config(config), config)),
      scaling_(config.scaling),
      tpdo1_(config.tpdo1_cob_id ? config.tpdo1_cob_id : canopen::tpdo_cob_id(1, config.node)),
      tpdo2_(config.tpdo2_cob_id ? config.tpdo2_cob_id : canopen::tpdo_cob_id(2, config.node)),
      rpdo1_(config.rpdo1_cob_id ? config.rpdo1_cob_id : canopen::rpdo_cob_id(1, config.node)),
      tpdo1_mapping_(cia402_tpdo1_mapping()),
      tpdo2_mapping_(cia402_tpdo2_mapping()),
      rpdo1_mapping_(cia402_rpdo1_mapping(config.mode)) {}

DriveFrameStatus Cia402Drive::on_frame(const CanFrame& frame, std::uint64_t now_ns) {
  if (frame.extended || (frame.id != tpdo1_ && frame.id != tpdo2_)) {
    return DriveFrameStatus::kNotForThisDrive;
  }
  const std::uint64_t t = frame.timestamp_ns ? frame.timestamp_ns : now_ns;
  std::array<std::int64_t, 2> v{};
  if (frame.id == tpdo1_) {
    if (canopen::decode_pdo(tpdo1_mapping_, frame, v) != PdoStatus::kOk) {
      ++malformed_frames_;
      return DriveFrameStatus::kMalformed;
    }
    const auto sw = static_cast<std::uint16_t>(v[0]);
    feedback_.have_status = true;
    feedback_.statusword = sw;
    feedback_.state = cia402::decode_state(sw);
    feedback_.fault = cia402::has_fault(sw);
    feedback_.warning = (sw & cia402::statusword::kWarning) != 0;
    feedback_.velocity_mps = scaling_.velocity_mps(static_cast<std::int32_t>(v[1]));
    feedback_.status_time_ns = t;
    return DriveFrameStatus::kTpdo1;
  }
  if (canopen::decode_pdo(tpdo2_mapping_, frame, v) != PdoStatus::kOk) {
    ++malformed_frames_;
    return DriveFrameStatus::kMalformed;
  }
  feedback_.have_position = true;
  feedback_.position_m = scaling_.position_m(static_cast<std::int32_t>(v[0]));
  feedback_.force_n = scaling_.force_n(static_cast<std::int16_t>(v[1]));
  feedback_.position_time_ns = t;
  return DriveFrameStatus::kTpdo2;
}

CommandStatus Cia402Drive::encode_rpdo1(std::uint16_t controlword, double force_n,
                                        double velocity_mps, CanFrame& frame) const {
  const Converted<std::int16_t> torque = scaling_.torque_per_mille(force_n);
  if (torque.status == ConversionStatus::kNotANumber) return CommandStatus::kNotANumber;
  bool saturated = torque.status == ConversionStatus::kSaturated;
  std::array<std::int64_t, 3> values{};
  std::size_t count = 0;
  if (config_.mode == cia402::Mode::kCyclicSynchronousTorque) {
    values = {controlword, torque.value, 0};
    count = 2;
  } else {
    const Converted<std::int32_t> velocity = scaling_.velocity_units(velocity_mps);
    if (velocity.status == ConversionStatus::kNotANumber) return CommandStatus::kNotANumber;
    saturated = saturated || velocity.status == ConversionStatus::kSaturated;
    values = {controlword, velocity.value, torque.value};
    count = 3;
  }
  CanFrame out{};
  if (canopen::encode_pdo(rpdo1_mapping_, std::span<const std::int64_t>(values.data(), count),
                          out) != PdoStatus::kOk) {
    return CommandStatus::kNotANumber;  // not reached: the conversions saturate to fit
  }
  out.id = rpdo1_;
  frame = out;
  return saturated ? CommandStatus::kSaturated : CommandStatus::kOk;
}

}  // namespace antisway::drivers
