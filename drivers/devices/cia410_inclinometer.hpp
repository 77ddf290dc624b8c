#pragma once
// CiA 410 inclinometer: the longitudinal slope 0x6010 (INTEGER16, in units of the resolution
// 0x6000, which is given in 0.001 degree: 10 = 0.01 deg) from TPDO1, turned into the sway angle
// in rad with a mounting offset and a sign; staleness (no new value within a timeout) and a range
// check. Time is an argument; nothing here reads a clock, allocates or throws after construction.

#include <cstdint>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/pdo.hpp"
#include "drivers/canopen/sync_pdo_age.hpp"

namespace antisway::drivers {

struct Cia410InclinometerConfig {
  canopen::NodeId node = 2;
  std::uint32_t tpdo1_cob_id = 0;  // 0 = 0x180 + node
  // 0x6000 in 0.001 deg; read at commissioning (set_resolution) where the device has it.
  std::uint16_t resolution_millideg = 1;
  double mounting_offset_rad = 0.0;  // subtracted after the sign: angle = sign * raw - offset
  bool invert_sign = false;
  std::uint64_t stale_after_ns = 20'000'000;  // > 0
  // The SYNC period of the master that triggers TPDO1 (transmission type 1); > 0: the slope is
  // stale only once that many SYNCs went unanswered too (canopen::SyncPdoAge), 0: on time alone.
  std::uint64_t sync_period_ns = 0;
  double max_abs_angle_rad = 0.5;  // |angle| beyond this is out of range (> 0)
};

canopen::PdoMapping cia410_tpdo1_mapping();  // 0x6010 i16

enum class InclinometerStatus : std::uint8_t {
  kOk,
  kNoData,      // no slope received yet
  kStale,       // the last slope is older than stale_after_ns (and its SYNCs, see SyncPdoAge)
  kOutOfRange,  // the last slope is beyond max_abs_angle_rad
};

const char* to_string(InclinometerStatus status);

struct InclinometerReading {
  InclinometerStatus status = InclinometerStatus::kNoData;
  double angle_rad = 0.0;     // the last value, also when stale or out of range
  std::uint64_t time_ns = 0;  // when it was received
  std::int16_t raw = 0;
  bool ok() const { return status == InclinometerStatus::kOk; }
};

enum class InclinometerFrameStatus : std::uint8_t { kNotForThisDevice, kSlope, kMalformed };

class Cia410Inclinometer {
 public:
  // Throws std::invalid_argument naming the field that is out of range.
  explicit Cia410Inclinometer(const Cia410InclinometerConfig& config);

  // Throws std::invalid_argument for 0 (construction / commissioning time only).
  void set_resolution(std::uint16_t resolution_millideg);

  // Time of the value: frame.timestamp_ns, or now_ns when the frame has none.
  InclinometerFrameStatus on_frame(const CanFrame& frame, std::uint64_t now_ns);
  // The master sent a SYNC (after the frames of this tick were passed to on_frame).
  void sync_sent() { age_.sync_sent(); }
  InclinometerReading read(std::uint64_t now_ns) const;

  // The angle a raw slope value means with the configured resolution, sign and offset.
  double angle_rad(std::int16_t raw) const;

  std::uint32_t tpdo1_cob_id() const { return cob_id_; }
  std::uint64_t malformed_frames() const { return malformed_frames_; }

 private:
  Cia410InclinometerConfig config_;
  std::uint32_t cob_id_;
  canopen::PdoMapping mapping_;
  double rad_per_count_ = 0.0;
  std::int16_t raw_ = 0;
  canopen::SyncPdoAge age_;
  std::uint64_t malformed_frames_ = 0;
};

}  // namespace antisway::drivers
