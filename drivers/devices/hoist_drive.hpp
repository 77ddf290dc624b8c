#pragma once
// The hoist's CiA 402 drive as the real-time loop sees it (cyclic synchronous velocity, the
// drive's own speed loop and brake hold the load): TPDO1 (statusword 0x6041 + velocity actual
// 0x606C) and TPDO2 (position actual 0x6064 + torque actual 0x6077) decoded through the drum into
// rope length, rope speed and hook force; RPDO1 (controlword 0x6040 + target velocity 0x60FF)
// encoded from a rope speed. Positive rope speed pays out (lowers: the rope grows). The per-cycle
// functions do not allocate and do not throw.

#include <cstdint>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/pdo.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "drivers/devices/hoist_drum.hpp"

namespace antisway::drivers {

struct HoistDriveConfig {
  canopen::NodeId node = 4;
  HoistDrumConfig drum;
  std::uint32_t tpdo1_cob_id = 0x184;
  std::uint32_t tpdo2_cob_id = 0x284;
  std::uint32_t rpdo1_cob_id = 0x204;
};

struct HoistFeedback {
  // From TPDO1.
  bool have_status = false;
  std::uint16_t statusword = 0;
  cia402::State state = cia402::State::kUnknown;
  bool fault = false;           // statusword bit 3
  double rope_speed_mps = 0.0;  // > 0: paying out
  std::uint64_t status_time_ns = 0;
  // From TPDO2.
  bool have_position = false;
  double rope_length_m = 0.0;
  double hook_force_n = 0.0;  // > 0: lifting (the load's weight while it hangs still)
  std::uint64_t position_time_ns = 0;
};

class HoistDrive {
 public:
  // Throws std::invalid_argument for a bad node id, a bad drum or a COB-ID that is not an
  // 11-bit identifier.
  explicit HoistDrive(const HoistDriveConfig& config);

  // Decodes a TPDO of this drive into feedback(); time is frame.timestamp_ns or else now_ns.
  // Reuses DriveFrameStatus: kTpdo1, kTpdo2, kMalformed (wrong length or RTR), kNotForThisDrive.
  DriveFrameStatus on_frame(const CanFrame& frame, std::uint64_t now_ns);
  const HoistFeedback& feedback() const { return feedback_; }
  std::uint64_t malformed_frames() const { return malformed_frames_; }

  // Controlword + rope speed as target velocity. On kNotANumber `frame` is left unchanged (send
  // a quick stop instead); a speed beyond the type's range is clipped (kSaturated).
  CommandStatus encode_rpdo1(std::uint16_t controlword, double rope_speed_mps,
                             CanFrame& frame) const;

  canopen::NodeId node() const { return config_.node; }
  const HoistDrum& drum() const { return drum_; }
  std::uint32_t tpdo1_cob_id() const { return config_.tpdo1_cob_id; }
  std::uint32_t tpdo2_cob_id() const { return config_.tpdo2_cob_id; }
  std::uint32_t rpdo1_cob_id() const { return config_.rpdo1_cob_id; }

 private:
  HoistDriveConfig config_;
  HoistDrum drum_;
  canopen::PdoMapping tpdo1_mapping_, tpdo2_mapping_, rpdo1_mapping_;
  HoistFeedback feedback_{};
  std::uint64_t malformed_frames_ = 0;
};

}  // namespace antisway::drivers
