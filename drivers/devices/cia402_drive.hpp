#pragma once
// The CiA 402 drive as the real-time loop sees it: TPDO1 (statusword 0x6041 + velocity actual
// 0x606C) and TPDO2 (position actual 0x6064 + torque actual 0x6077) decoded into SI, and RPDO1
// encoded from SI for cyclic synchronous torque (mode 10: controlword 0x6040 + target torque
// 0x6071) or cyclic synchronous velocity (mode 9: controlword + target velocity 0x60FF + torque
// offset 0x60B2). The per-cycle functions do not allocate and do not throw.

#include <cstdint>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/pdo.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "drivers/devices/drive_scaling.hpp"

namespace antisway::drivers {

struct Cia402DriveConfig {
  canopen::NodeId node = 1;
  cia402::Mode mode = cia402::Mode::kCyclicSynchronousTorque;
  DriveScalingConfig scaling;
  // 0 = the predefined connection set (0x180 / 0x280 / 0x200 + node).
  std::uint32_t tpdo1_cob_id = 0;
  std::uint32_t tpdo2_cob_id = 0;
  std::uint32_t rpdo1_cob_id = 0;
};

// The mappings this driver decodes and encodes (also what commissioning writes).
canopen::PdoMapping cia402_tpdo1_mapping();  // 0x6041 u16, 0x606C i32
canopen::PdoMapping cia402_tpdo2_mapping();  // 0x6064 i32, 0x6077 i16
canopen::PdoMapping cia402_rpdo1_mapping(cia402::Mode mode);

struct DriveFeedback {
  // From TPDO1.
  bool have_status = false;
  std::uint16_t statusword = 0;
  cia402::State state = cia402::State::kUnknown;
  bool fault = false;    // statusword bit 3
  bool warning = false;  // statusword bit 7
  double velocity_mps = 0.0;
  std::uint64_t status_time_ns = 0;
  // From TPDO2.
  bool have_position = false;
  double position_m = 0.0;
  double force_n = 0.0;  // cart force that the actual torque makes
  std::uint64_t position_time_ns = 0;
};

enum class DriveFrameStatus : std::uint8_t {
  kNotForThisDrive,
  kTpdo1,
  kTpdo2,
  kMalformed,  // on a TPDO COB-ID of this drive but the wrong length or an RTR frame
};

enum class CommandStatus : std::uint8_t {
  kOk,
  kSaturated,   // a set-point was clipped to its type's range (frame still built)
  kNotANumber,  // a set-point was NaN: no frame built, send a quick stop instead
};

const char* to_string(DriveFrameStatus status);
const char* to_string(CommandStatus status);

class Cia402Drive {
 public:
  // Throws std::invalid_argument for a bad node id, a bad mode or bad scaling.
  explicit Cia402Drive(const Cia402DriveConfig& config);

  // Decodes a TPDO of this drive into feedback(); time is frame.timestamp_ns or else now_ns.
  DriveFrameStatus on_frame(const CanFrame& frame, std::uint64_t now_ns);
  const DriveFeedback& feedback() const { return feedback_; }
  std::uint64_t malformed_frames() const { return malformed_frames_; }

  // CST: force -> target torque. CSV: velocity -> target velocity and force -> torque offset.
  // The velocity is ignored in CST. On kNotANumber `frame` is left unchanged.
  CommandStatus encode_rpdo1(std::uint16_t controlword, double force_n, double velocity_mps,
                             CanFrame& frame) const;

  cia402::Mode mode() const { return config_.mode; }
  canopen::NodeId node() const { return config_.node; }
  std::uint32_t tpdo1_cob_id() const { return tpdo1_; }
  std::uint32_t tpdo2_cob_id() const { return tpdo2_; }
  std::uint32_t rpdo1_cob_id() const { return rpdo1_; }
  const DriveScaling& scaling() const { return scaling_; }

 private:
  Cia402DriveConfig config_;
  DriveScaling scaling_;
  std::uint32_t tpdo1_, tpdo2_, rpdo1_;
  canopen::PdoMapping tpdo1_mapping_, tpdo2_mapping_, rpdo1_mapping_;
  DriveFeedback feedback_{};
  std::uint64_t malformed_frames_ = 0;
};

}  // namespace antisway::drivers
