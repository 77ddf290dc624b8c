#pragma once
// The hoist, the daemon's second motion. Its CiA 402 drive runs cyclic synchronous velocity: the
// drive's own speed loop and brake hold the load, the daemon sends a rope speed each SYNC. This
// axis enables the drive once commissioning is done, ramps the rope speed reference from the
// operator's up/down buttons and holds it back before the soft limits (control::HoistReference),
// and watches the hoist: a drive fault, the drive leaving Operation enabled, its feedback
// missing, the rope length implausible. Each of them is a hoist fault: the drive's quick stop,
// then disable voltage (its brake holds the load), and the caller brings the travel axis to a
// controlled stop (HoistOutput::fault_reason). The rope length it measures is the travel
// controller's pendulum length (rope()). Called by the 1 kHz loop: after construction nothing
// allocates and nothing throws; fault reasons are string literals.

#include <cstdint>

#include "control/hoist_reference.hpp"
#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/sync_pdo_age.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "drivers/devices/hoist_drive.hpp"

namespace antisway::core {

struct HoistWatchConfig {
  // The rope length is implausible outside [rope_length_min_m - margin, rope_length_max_m +
  // margin] (the soft limits stop the hook well inside), ...
  double rope_length_margin_m = 0.2;
  // ... or when two samples a SYNC apart differ by more than the speed limit allows plus this
  // (an encoder or a position that jumped).
  double rope_jump_m = 0.01;
  // TPDO1 or TPDO2 missing this long and as many SYNCs while the drive is enabled: feedback lost.
  std::uint64_t feedback_stale_after_ns = 20'000'000;
};

struct HoistAxisConfig {
  drivers::HoistDriveConfig drive;
  control::HoistReferenceConfig reference;  // reference.period_s = the SYNC period
  drivers::cia402::EnableSequencer::Options enable;
  HoistWatchConfig watch;
  // A hoist fault with the drive still in Operation enabled: its quick stop until the rope stands
  // (below stopped_speed_mps) or this long, then disable voltage (the brake holds).
  double quick_stop_timeout_s = 2.0;
  double stopped_speed_mps = 0.01;
};

enum class HoistState : std::uint8_t {
  kOff,       // before commissioning: nothing is sent
  kEnabling,  // the CiA 402 enable sequence
  kEnabled,   // Operation enabled: the reference drives the rope
  kStopping,  // a hoist fault: the drive's quick stop
  kFault,     // disable voltage, the brake holds; until the operator's fault reset
};

const char* to_string(HoistState state);

struct HoistInputs {
  std::int64_t now_ns = 0;
  control::HoistCommand command = control::HoistCommand::kNone;
  // The travel axis is not driving (stopping, fault, jog): no new hoist motion, the reference
  // ramps to 0 and the drive holds the load.
  bool hold = false;
  int periods = 1;  // periods since the last tick (a late tick catches up)
};

struct HoistOutput {
  bool cyclic = false;  // RPDO1 goes out with each SYNC
  drivers::CanFrame rpdo1{};
  HoistState state = HoistState::kOff;
  double reference_mps = 0.0;  // the rope speed sent (> 0 pays out)
  // Non-null on the tick the hoist faulted: the reason, for the travel's controlled stop and the
  // log.
  const char* fault_reason = nullptr;
  // The soft limit that holds the reference back, and whether it changed on this tick (for one
  // log line each time the hook reaches or leaves an end).
  control::HoistLimit limit = control::HoistLimit::kNone;
  bool limit_changed = false;
};

// The rope as the travel controller sees it: the last plausible length and speed.
struct HoistRope {
  bool valid = false;  // a plausible length has been measured and none since was implausible
  double length_m = 0.0;
  double speed_mps = 0.0;  // > 0 pays out
};

class HoistAxis {
 public:
  // Throws std::invalid_argument naming what is wrong (the drive, the reference, the watch).
  explicit HoistAxis(const HoistAxisConfig& config);

  // A frame from the bus: true when it was the hoist drive's (malformed ones too, counted).
  bool on_frame(const drivers::CanFrame& frame, std::uint64_t now_ns);
  void sync_sent();
  // Commissioning is done: the enable sequence starts with the next tick.
  void start();
  HoistOutput tick(const HoistInputs& in);
  // The operator's fault reset: from kFault through the enable sequence again, when the drive
  // answers and the rope is plausible; false with the reason otherwise (nothing changes).
  bool fault_reset(std::int64_t now_ns, const char*& refused_reason);
  // Why fault_reset() would refuse now (nullptr: it would not, or the hoist is not in fault).
  const char* reset_refusal(std::int64_t now_ns) const;

  HoistState state() const { return state_; }
  HoistRope rope() const { return rope_; }
  const drivers::HoistFeedback& feedback() const { return drive_.feedback(); }
  const drivers::HoistDrive& drive() const { return drive_; }
  const char* last_fault() const { return last_fault_; }
  std::uint64_t malformed_frames() const { return drive_.malformed_frames(); }

 private:
  const char* check(std::int64_t now_ns);
  bool plausible_length(double rope_length_m) const;  // within the soft limits and the margin
  void take_position();
  std::uint16_t stopping_controlword(const HoistInputs& in);

  HoistAxisConfig config_;
  drivers::HoistDrive drive_;
  control::HoistReference reference_;
  drivers::cia402::EnableSequencer sequencer_;
  drivers::canopen::SyncPdoAge status_age_, position_age_;
  HoistState state_ = HoistState::kOff;
  HoistRope rope_{};
  bool rope_implausible_ = false;
  const char* implausible_reason_ = nullptr;
  bool new_position_ = false;
  bool have_previous_ = false;
  double previous_length_m_ = 0.0;
  std::uint64_t syncs_ = 0, syncs_at_previous_ = 0;
  std::int64_t stop_since_ns_ = 0;
  const char* last_fault_ = "";
  control::HoistLimit limit_ = control::HoistLimit::kNone;
};

}  // namespace antisway::core
