#pragma once
// CiA 402 (IEC 61800-7-201) device control: the statusword decoded to the power drive system
// state, the controlword commands of the state transitions, and a small pure sequencer that
// says which controlword to send next to bring a drive to Operation enabled.
//
// No I/O, no clock of its own, no allocation: the real-time loop calls next() once per cycle with
// its time and the statusword of the latest TPDO, and sends the controlword it returns.

#include <cstddef>
#include <cstdint>
#include <optional>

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

// The last statusword as a log's text: "last statusword 0x0231 'Ready to switch on'", or "no
// statusword received". Returns snprintf's count; no allocation.
int format_statusword(char* out, std::size_t size, std::optional<std::uint16_t> statusword);

// Which controlword to send next to reach Operation enabled from the state the statusword shows,
// and how long each step may take, in seconds whatever the tick rate (the caller gives the time
// of every step).
//  - Every state of the way (Switch on disabled, Ready to switch on, Switched on, and the states
//    that lead back to it: Not ready to switch on, Quick stop active, Fault reaction active) must
//    give way to the next within step_timeout_s of the first statusword that showed it. A drive
//    that answers late is waited for; one that never answers fails with the state it did not
//    reach and the statusword it showed.
//  - The whole sequence, fault resets included, ends within sequence_timeout_s of the first step
//    after construction or reset() (a drive that bounces between states fails too).
//  - Fault reset (transition 15) is the rising edge of controlword bit 7: bit 7 low for at least
//    fault_reset_low_s (and one step), then high until the statusword leaves Fault, at most
//    fault_reset_timeout_s, so that the drive sees each level for at least one of its own cycles
//    however late it answers; then low again for the next attempt, max_fault_resets in all.
// After a failure it sends disable voltage (0) and reports kFailed until reset().
class EnableSequencer {
 public:
  struct Options {
    double step_timeout_s = 1.0;
    double sequence_timeout_s = 2.0;
    double fault_reset_low_s = 0.01;
    double fault_reset_timeout_s = 0.5;
    unsigned max_fault_resets = 3;
  };
  enum class Progress : std::uint8_t { kInProgress, kOperationEnabled, kFailed };
  struct Step {
    std::uint16_t controlword;
    State state;  // kUnknown before the first statusword
    Progress progress;
  };
  // Why the sequence failed.
  struct Failure {
    enum class Kind : std::uint8_t { kNone, kStepTimeout, kSequenceTimeout, kFaultPersists };
    Kind kind = Kind::kNone;
    State awaited = State::kOperationEnabled;  // what the failed step waited for
    double timeout_s = 0.0;                    // the time it had
    std::optional<std::uint16_t> statusword;   // the last one seen
    unsigned fault_resets = 0;                 // reset edges sent
  };

  EnableSequencer() = default;
  // Throws std::invalid_argument naming the option that is not positive (or max_fault_resets 0).
  explicit EnableSequencer(const Options& options);

  // One step at `now_ns` with the drive's latest statusword (std::nullopt: none received yet).
  Step next(std::int64_t now_ns, std::optional<std::uint16_t> statusword);
  // Halt (bit 8) in every controlword sent from now on.
  void set_halt(bool halt) { halt_ = halt; }
  bool halt() const { return halt_; }
  // Forgets fault-reset attempts and a failure; the timeouts start again at the next step.
  void reset();

  const Options& options() const { return options_; }
  const Failure& failure() const { return failure_; }
  unsigned fault_resets_sent() const { return fault_resets_; }
  std::uint16_t last_controlword() const { return last_cw_; }

 private:
  std::uint16_t fault_step(std::int64_t now_ns);
  void fail(Failure::Kind kind, State awaited, double timeout_s);

  Options options_{};
  bool halt_ = false;
  bool started_ = false;
  std::int64_t started_ns_ = 0;
  State state_ = State::kUnknown;  // the state of the previous step's statusword
  bool have_state_ = false;
  std::int64_t state_since_ns_ = 0;
  std::optional<std::uint16_t> last_sw_;
  unsigned fault_resets_ = 0;
  bool bit7_high_ = false;           // the last controlword had bit 7 set
  std::int64_t level_since_ns_ = 0;  // the first step that sent bit 7 at its present level
  Failure failure_{};
  std::uint16_t last_cw_ = controlword::kDisableVoltage;
};

// "drive did not reach 'Switched on' within 0.5 s (last statusword 0x0231 'Ready to switch on')",
// "drive did not leave 'Fault' within 0.5 s of fault reset 3 of 3 (last statusword 0x0218
// 'Fault')". Returns snprintf's count; no allocation.
int format_failure(char* out, std::size_t size, const EnableSequencer::Failure& failure,
                   unsigned max_fault_resets);

const char* to_string(EnableSequencer::Progress progress);

}  // namespace antisway::drivers::cia402
