#pragma once
// The operator's two buttons (forward, backward), from a CiA 401 I/O module's digital inputs
// (TPDO1, 0x6000 sub 1..) or from GPIO lines through libgpiod (v1 API). Both share the pure
// part: active-low inversion, debounce over N samples, and "both at once reads as none" (the
// paper's reference (6): forward -> +alpha, backward -> -alpha, neither or both -> 0). With a
// hoist the CiA 401 module also carries its two buttons (up, down), decoded the same way on their
// own pair, and so do two more GPIO lines (issue 15).

#include <cstdint>
#include <string>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/sync_pdo_age.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace antisway::drivers {

struct ButtonState {
  bool forward = false;
  bool backward = false;
  bool hoist_up = false;  // the hoist's pair; never both, and false without a hoist
  bool hoist_down = false;
  bool operator==(const ButtonState&) const = default;
};

// +1 forward, -1 backward, 0 neither (a combined state never has both).
constexpr int direction(ButtonState b) { return b.forward ? 1 : (b.backward ? -1 : 0); }
// +1 up (the rope shortens), -1 down, 0 neither.
constexpr int hoist_direction(ButtonState b) { return b.hoist_up ? 1 : (b.hoist_down ? -1 : 0); }

// Both pressed at once means neither.
constexpr ButtonState combine_buttons(bool forward, bool backward) {
  return (forward && backward) ? ButtonState{} : ButtonState{forward, backward};
}

// One input: the output changes only after `samples` consecutive samples agree on the new level
// (samples = 1: no debounce). Starts released.
class Debouncer {
 public:
  // Throws std::invalid_argument for 0 samples.
  explicit Debouncer(unsigned samples = 1);
  bool update(bool level);
  bool state() const { return state_; }
  void reset(bool state = false);

 private:
  unsigned samples_;
  unsigned run_ = 0;  // consecutive samples differing from state_
  bool state_ = false;
};

// Raw line levels -> debounced, combined buttons.
class ButtonDecoder {
 public:
  ButtonDecoder(unsigned debounce_samples, bool active_low);
  ButtonState update(bool forward_level, bool backward_level);
  ButtonState state() const { return combine_buttons(forward_.state(), backward_.state()); }
  // Both debounced buttons pressed (state() reads that as neither).
  bool both_pressed() const { return forward_.state() && backward_.state(); }
  void reset();

 private:
  Debouncer forward_, backward_;
  bool active_low_;
};

// kLinesLost: the GPIO chip went away (ENODEV: unplugged, driver unbound); the requested lines
// never come back, so the buttons read released until the daemon is restarted.
enum class InputHealth : std::uint8_t { kOk, kNoData, kStale, kReadError, kLinesLost };
const char* to_string(InputHealth health);

class OperatorInputs {
 public:
  virtual ~OperatorInputs() = default;
  // The buttons as of now_ns; released whenever health() is not kOk. GPIO samples its lines
  // here (one sample per call); the CiA 401 module samples on each received PDO.
  virtual ButtonState update(std::uint64_t now_ns) = 0;
  virtual InputHealth health() const = 0;
  // Both buttons pressed at once (update() reads that as neither), for the log and the status.
  virtual bool both_pressed() const { return false; }
};

struct Cia401InputsConfig {
  canopen::NodeId node = 3;
  std::uint32_t tpdo1_cob_id = 0;  // 0 = 0x180 + node
  // Bit numbers in the PDO payload: bit n is bit n % 8 of byte n / 8 (byte 0 = 0x6000 sub 1).
  unsigned forward_bit = 0;
  unsigned backward_bit = 1;
  // The hoist's buttons on the same module (a configuration with a hoist), with the same
  // polarity and debounce; distinct bits from the travel buttons'.
  bool hoist_buttons = false;
  unsigned hoist_up_bit = 2;
  unsigned hoist_down_bit = 3;
  bool active_low = false;
  unsigned debounce_samples = 3;
  // Buttons read released when no PDO came for this long (0 = never stale).
  std::uint64_t stale_after_ns = 100'000'000;
  // The SYNC period of the master that triggers the module's TPDO1 (transmission type 1); > 0:
  // stale only once that many SYNCs went unanswered too (canopen::SyncPdoAge), 0: on time alone.
  std::uint64_t sync_period_ns = 0;
};

enum class InputFrameStatus : std::uint8_t { kNotForThisDevice, kSample, kMalformed };

class Cia401Inputs final : public OperatorInputs {
 public:
  // Throws std::invalid_argument for a bad node id, bits above 63, equal bits or 0 samples.
  explicit Cia401Inputs(const Cia401InputsConfig& config);

  // Each PDO of the module is one debounce sample; time is frame.timestamp_ns or else now_ns.
  InputFrameStatus on_frame(const CanFrame& frame, std::uint64_t now_ns);
  ButtonState update(std::uint64_t now_ns) override;
  // The master sent a SYNC (after the frames of this tick were passed to on_frame).
  void sync_sent() { age_.sync_sent(); }
  bool both_pressed() const override { return decoder_.both_pressed(); }
  bool both_hoist_pressed() const { return hoist_decoder_.both_pressed(); }
  InputHealth health() const override { return health_; }

  std::uint32_t tpdo1_cob_id() const { return cob_id_; }
  std::uint64_t malformed_frames() const { return malformed_frames_; }

 private:
  Cia401InputsConfig config_;
  std::uint32_t cob_id_;
  ButtonDecoder decoder_;
  ButtonDecoder hoist_decoder_;  // up as "forward", down as "backward"
  canopen::SyncPdoAge age_;
  InputHealth health_ = InputHealth::kNoData;
  std::uint64_t malformed_frames_ = 0;
};

struct GpioInputsConfig {
  std::string chip = "gpiochip0";  // name as gpiod_chip_open_by_name takes it
  unsigned forward_line = 0;
  unsigned backward_line = 1;
  bool active_low = true;  // buttons to ground with pull-ups are the usual wiring
  unsigned debounce_samples = 5;
  std::string consumer = "antisway";
  // With a hoist: its up and down buttons on two more lines of the same chip, with the same
  // polarity and debounce; all four lines distinct.
  bool hoist_buttons = false;
  unsigned hoist_up_line = 2;
  unsigned hoist_down_line = 3;
};

class GpioInputs final : public OperatorInputs {
 public:
  // Opens the chip and requests the lines as inputs (two, four with the hoist's). Throws
  // std::invalid_argument for a line used twice, std::runtime_error naming the chip, the line
  // and the system error when opening or a request fails.
  explicit GpioInputs(const GpioInputsConfig& config);
  ~GpioInputs() override;
  GpioInputs(const GpioInputs&) = delete;
  GpioInputs& operator=(const GpioInputs&) = delete;

  // One sample of the lines. A failed read: released, debounced anew once reads work again
  // (kReadError), or for good when the chip is gone (kLinesLost, latched: no more reads).
  ButtonState update(std::uint64_t now_ns) override;
  bool both_pressed() const override { return decoder_.both_pressed(); }
  bool both_hoist_pressed() const { return hoist_decoder_.both_pressed(); }
  InputHealth health() const override { return health_; }
  std::uint64_t read_errors() const { return read_errors_; }
  bool lines_lost() const { return health_ == InputHealth::kLinesLost; }

 private:
  GpioInputsConfig config_;
  ButtonDecoder decoder_;
  ButtonDecoder hoist_decoder_;  // up as "forward", down as "backward"
  gpiod_chip* chip_ = nullptr;
  gpiod_line* forward_ = nullptr;
  gpiod_line* backward_ = nullptr;
  gpiod_line* hoist_up_ = nullptr;  // null without the hoist's buttons
  gpiod_line* hoist_down_ = nullptr;
  InputHealth health_ = InputHealth::kNoData;
  std::uint64_t read_errors_ = 0;
};

}  // namespace antisway::drivers
