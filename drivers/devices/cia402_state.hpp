#pragma once
// CiA 402 (IEC 61800-7-201) device control: the statusword decoded to the power drive system
// state, the controlword commands of the state transitions, and a small pure sequencer that
// says which controlword to send next to bring a drive to Operation enabled.
//
// No I/O, no clock, no allocation: the real-time loop calls next() once per cycle with the
// statusword of the latest TPDO and sends the controlword it returns.

#include <cstdint>

namespace antisway::drivers::cia402 {

enum class State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,  // a bit pattern CiA 402 does not define
};

const char* to_string(State state);

// Statusword (0x6041) bits.
namespace statusword {
inline constexpr std::uint16_t kReadyToSwitchOn = 1u << 0;
inline constexpr std::uint16_t kSwitchedOn = 1u << 1;
inline constexpr std::uint16_t kOperationEnabled = 1u << 2;
inline constexpr std::uint16_t kFault = 1u << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1u << 4;
inline constexpr std::uint16_t kQuickStop = 1u << 5;  // 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1u << 6;
inline constexpr std::uint16_t kWarning = 1u << 7;
inline constexpr std::uint16_t kRemote = 1u << 9;
inline constexpr std::uint16_t kTargetReached = 1u << 10;
inline constexpr std::uint16_t kInternalLimitActive = 1u << 11;
}  // namespace statusword

// Controlword (0x6040) commands (bits 0..3 and 7) and bits.
namespace controlword {
inline constexpr std::uint16_t kShutdown = 0x0006;          // transitions 2, 6, 8
inline constexpr std::uint16_t kSwitchOn = 0x0007;          // transition 3
inline constexpr std::uint16_t kEnableOperation = 0x000F;   // transitions 4, 16
inline constexpr std::uint16_t kDisableVoltage = 0x0000;    // transitions 7, 9, 10, 12
inline constexpr std::uint16_t kQuickStop = 0x0002;         // transitions 7, 10, 11
inline constexpr std::uint16_t kDisableOperation = 0x0007;  // transition 5
inline constexpr std::uint16_t kFaultReset = 0x0080;        // transition 15, on the rising edge
inline constexpr std::uint16_t kHaltBit = 0x0100;           // bit 8: stop with the profile ramp
}  // namespace controlword

// The state by the masks of CiA 402: 0x4F for Not ready to switch on, Switch on disabled, Fault
// reaction active and Fault; 0x6F for the others.
State decode_state(std::uint16_t statusword);

constexpr bool has_fault(std::uint16_t sw) { return (sw & statusword::kFault) != 0; }
constexpr std::uint16_t with_halt(std::uint16_t cw, bool halt) {
  return halt ? static_cast<std::uint16_t>(cw | controlword::kHaltBit)
              : static_cast<std::uint16_t>(cw & ~controlword::kHaltBit);
}

// Mode of operation (0x6060 / 0x6061) values this project uses.
enum class Mode : std::int8_t {
  kCyclicSynchronousVelocity = 9,
  kCyclicSynchronousTorque = 10,
};

// Drives differ on whether 0x6060 may be written while the mode is already active and whether
// the halt bit must be clear: these options say what to do, the answers are pure.
struct ModeChangeOptions {
  bool clear_halt_before_mode_change = true;
};
// True if a write of 0x6060 is needed: a drive already displaying the requested mode in 0x6061
// is fine as it is (no error, no write).
constexpr bool mode_change_needed(std::int8_t requested, std::int8_t displayed) {
  return requested != displayed;
}
// The controlword to send before writing 0x6060 (halt cleared if the option says so).
constexpr std::uint16_t controlword_before_mode_change(std::uint16_t current,
                                                       const ModeChangeOptions& options) {
  return options.clear_halt_before_mode_change ? with_halt(current, false) : current;
}

// Which controlword to send next to reach Operation enabled from the state the statusword
// shows. Fault reset is a rising edge of bit 7: the sequencer holds bit 7 low for
// `fault_reset_low_cycles`, then high for `fault_reset_high_cycles`, and counts each edge; after
// `max_fault_resets` edges without leaving Fault it reports kFaultPersists and sends 0.
class EnableSequencer {
 public:
  struct Options {
    unsigned max_fault_resets = 3;
    unsigned fault_reset_low_cycles = 1;
    unsigned fault_reset_high_cycles = 10;
  };
  enum class Progress : std::uint8_t { kInProgress, kOperationEnabled, kFaultPersists };
  struct Step {
    std::uint16_t controlword;
    State state;
    Progress progress;
  };

  EnableSequencer() = default;
  // Throws std::invalid_argument for zero cycle counts.
  explicit EnableSequencer(const Options& options);

  Step next(std::uint16_t statusword);
  // Halt (bit 8) in every controlword sent from now on.
  void set_halt(bool halt) { halt_ = halt; }
  bool halt() const { return halt_; }
  // Forgets fault-reset attempts (e.g. when the operator acknowledges).
  void reset();

  unsigned fault_resets_sent() const { return fault_resets_; }
  std::uint16_t last_controlword() const { return last_cw_; }

 private:
  std::uint16_t fault_step();

  Options options_{};
  bool halt_ = false;
  unsigned fault_resets_ = 0;
  unsigned phase_cycles_ = 0;  // cycles spent in the current low/high phase of the reset
  bool reset_high_ = false;
  std::uint16_t last_cw_ = controlword::kDisableVoltage;
};

const char* to_string(EnableSequencer::Progress progress);

}  // namespace antisway::drivers::cia402
