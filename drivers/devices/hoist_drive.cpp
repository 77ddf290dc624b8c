#include "drivers/devices/hoist_drive.hpp"

#include <array>
#include <span>
#include <stdexcept>
#include <string>

#include "drivers/devices/hoist_pdos.hpp"

namespace antisway::drivers {

namespace {
const HoistDriveConfig& checked(const HoistDriveConfig& c) {
  if (!canopen::is_valid_node_id(c.node)) {
    throw std::invalid_argument("hoist drive: node id " + std::to_string(c.node) +
                                " is outside 1..127");
  }
  for (const std::uint32_t id : {c.tpdo1_cob_id, c.tpdo2_cob_id, c.rpdo1_cob_id}) {
    if (id == 0 || id > 0x7FF) {
      throw std::invalid_argument("hoist drive: COB-ID " + std::to_string(id) +
                                  " is not an 11-bit identifier");
    }
  }
  return c;
}
}  // namespace

HoistDrive::HoistDrive(const HoistDriveConfig& config)
    : config_(checked(config)),
      drum_(config.drum),
      tpdo1_mapping_(cia402_tpdo1_mapping()),
      tpdo2_mapping_(cia402_tpdo2_mapping()),
      rpdo1_mapping_(hoist_rpdo1_mapping()) {}

DriveFrameStatus HoistDrive::on_frame(const CanFrame& frame, std::uint64_t now_ns) {
  if (frame.extended || (frame.id != config_.tpdo1_cob_id && frame.id != config_.tpdo2_cob_id)) {
    return DriveFrameStatus::kNotForThisDrive;
  }
  const std::uint64_t t = frame.timestamp_ns ? frame.timestamp_ns : now_ns;
  std::array<std::int64_t, 2> v{};
  if (frame.id == config_.tpdo1_cob_id) {
    if (canopen::decode_pdo(tpdo1_mapping_, frame, v) != canopen::PdoStatus::kOk) {
      ++malformed_frames_;
      return DriveFrameStatus::kMalformed;
    }
    const auto sw = static_cast<std::uint16_t>(v[0]);
    feedback_.have_status = true;
    feedback_.statusword = sw;
    feedback_.state = cia402::decode_state(sw);
    feedback_.fault = cia402::has_fault(sw);
    feedback_.rope_speed_mps = drum_.rope_speed_mps(static_cast<std::int32_t>(v[1]));
    feedback_.status_time_ns = t;
    return DriveFrameStatus::kTpdo1;
  }
  if (canopen::decode_pdo(tpdo2_mapping_, frame, v) != canopen::PdoStatus::kOk) {
    ++malformed_frames_;
    return DriveFrameStatus::kMalformed;
  }
  feedback_.have_position = true;
  feedback_.rope_length_m = drum_.rope_length_m(static_cast<std::int32_t>(v[0]));
  feedback_.hook_force_n = drum_.hook_force_n(static_cast<std::int16_t>(v[1]));
  feedback_.position_time_ns = t;
  return DriveFrameStatus::kTpdo2;
}

CommandStatus HoistDrive::encode_rpdo1(std::uint16_t controlword, double rope_speed_mps,
                                       CanFrame& frame) const {
  const Converted<std::int32_t> velocity = drum_.velocity_units(rope_speed_mps);
  if (velocity.status == ConversionStatus::kNotANumber) return CommandStatus::kNotANumber;
  const std::array<std::int64_t, 2> values{controlword, velocity.value};
  CanFrame out{};
  if (canopen::encode_pdo(rpdo1_mapping_, std::span<const std::int64_t>(values), out) !=
      canopen::PdoStatus::kOk) {
    return CommandStatus::kNotANumber;  // not reached: the conversion saturates to fit
  }
  out.id = config_.rpdo1_cob_id;
  frame = out;
  return velocity.status == ConversionStatus::kSaturated ? CommandStatus::kSaturated
                                                         : CommandStatus::kOk;
}

}  // namespace antisway::drivers
