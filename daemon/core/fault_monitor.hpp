#pragma once
// The loop's fault rules (the fault table of the README) as a pure function of what the loop
// saw: heartbeat events, EMCYs, the inclinometer's health, the bus watch's actions, the button
// inputs and the operator's fault reset go in; decisions come out (a supervisor fault or a
// controlled stop with its reason literal, the inclinometer failed so the fallback takes over,
// the buttons lost, an NMT start to send, a fault reset accepted or refused with its text).
// The caller applies them: it sends the frames, calls the Supervisor, tells the axis and logs.
// The monitor keeps only the latches the rules need (inclinometer failed, buttons armed, which
// nodes were seen operational, drive rebooted, the bus state). No bus, no clock (time is not
// needed: the rules are on events), no allocation, no throw; every text is a string literal.

#include <array>
#include <cstdint>

#include "daemon/core/bus_watch.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"
#include "drivers/devices/operator_inputs.hpp"

namespace antisway::core {

// What the loop does when the inclinometer fails (safety.on_inclinometer_fault).
enum class InclinometerFaultReaction : std::uint8_t {
  kZvOpenLoop,      // the operator finishes the motion on the open-loop fallback (degraded)
  kControlledStop,  // a controlled stop on the open-loop fallback, then the drive disabled
};
const char* to_string(InclinometerFaultReaction reaction);

struct FaultMonitorConfig {
  drivers::canopen::NodeId drive_node = 1;
  drivers::canopen::NodeId inclinometer_node = 2;
  drivers::canopen::NodeId io_node = 3;  // 0: the buttons are not a CANopen node (e.g. GPIO)
  InclinometerFaultReaction on_inclinometer_fault = InclinometerFaultReaction::kZvOpenLoop;
  drivers::canopen::NodeId hoist_node = 0;  // 0: no hoist
};

// What the caller does; null / false: nothing. At most one of fault, controlled_stop and
// fault_after_stop is set.
struct FaultDecision {
  const char* fault = nullptr;            // Supervisor::fault with this reason
  const char* controlled_stop = nullptr;  // Supervisor::request_stop with this reason
  // Supervisor::fault_after_stop: the travel's controlled stop, then fault (the hoist lost: its
  // own brake holds the load, the travel stops without sway).
  const char* fault_after_stop = nullptr;
  // The inclinometer has just failed (latched): the open-loop fallback, when there is one, takes
  // over on the next tick that runs a scheme.
  const char* inclinometer_failed = nullptr;
  const char* buttons_lost = nullptr;  // the buttons have just been lost: log it
  bool send_nmt_start = false;         // NMT start to nmt_start_node (0: all nodes)
  drivers::canopen::NodeId nmt_start_node = 0;
  bool bus_event = false;  // the bus watch's reason is news for the log
};

// The button inputs of this tick, from whichever source reads them.
struct ButtonInputs {
  drivers::InputHealth health = drivers::InputHealth::kNoData;
  drivers::ButtonState sample{};  // as the source read them (both pressed reads as neither)
  bool both_pressed = false;
};
struct ButtonsDecision {
  drivers::ButtonState buttons{};   // what drives the reference: released unless armed
  const char* lost = nullptr;       // the buttons have just been lost: log it
  bool both_pressed = false;        // this tick (counted)
  bool both_pressed_began = false;  // the first tick of it: log it
};

// What a fault reset needs to know of the nodes.
struct FaultResetInputs {
  bool drive_heartbeat_missing = false;
  bool drive_have_status = false;
  std::int64_t drive_status_age_ns = 0;  // since the drive's last statusword
  bool inclinometer_healthy = false;     // reading ok and not frozen
  // The drive's last heartbeat says pre-operational (its PDOs stopped, e.g. its consumer of the
  // master's heartbeat expired while its cable was cut).
  bool drive_pre_operational = false;
  // Why the inclinometer is unhealthy, for the answer in ready (answer_inclinometer_reset).
  drivers::InclinometerStatus inclinometer_status = drivers::InclinometerStatus::kOk;
  bool inclinometer_frozen = false;
  bool inclinometer_heartbeat_missing = false;
  // The drive's velocity actual is beyond the speed limit (a pushed or coasting cart): enabled
  // now, the drive could not take it over within the guard's margin
  // (SpeedGuard::too_fast_to_reset).
  bool cart_beyond_speed_limit = false;
};
struct FaultResetAnswer {
  bool accepted = false;
  const char* text = "";  // the operator's answer
  // Accepted: the inclinometer is believed again (its latch cleared: the axis leaves the
  // fallback and forgets its frozen watch); otherwise a fallback that drove is engaged again.
  bool inclinometer_cleared = false;
  FaultDecision decision;  // accepted: NMT start to all (nodes a lost master heartbeat stopped)
};

// The monitor's latches and last texts, for the loop's health (RtCycle::health()). Texts are
// string literals.
struct FaultStatus {
  bool inclinometer_failed = false;  // latched until a fault reset finds it healthy
  const char* inclinometer_reason = "";
  bool buttons_lost = false;  // buttons read released (I/O module lost or not re-armed)
  const char* buttons_reason = "";
  drivers::BusState bus_state = drivers::BusState::kErrorActive;
  const char* bus_reason = "";
  std::uint16_t last_emcy_code = 0;
  std::uint8_t last_emcy_node = 0;
  const char* last_emcy_text = "";
  std::uint64_t fault_resets_accepted = 0, fault_resets_refused = 0;
  const char* last_fault_reset = "";  // the answer to the last fault reset request
};

class FaultMonitor {
 public:
  explicit FaultMonitor(const FaultMonitorConfig& config) : config_(config) {}

  // Whether an open-loop fallback exists (RtCycle::set_fallback): then a failed inclinometer
  // degrades instead of stopping (unless on_inclinometer_fault says stop).
  void set_fallback_present(bool present) { fallback_present_ = present; }

  // Heartbeat events (frames and timeouts). Before commissioning nothing is a fault.
  FaultDecision on_heartbeat(const drivers::canopen::HeartbeatEvent& e, bool commissioned);
  // A well-formed EMCY.
  FaultDecision on_emcy(const drivers::canopen::Emcy& emcy, bool commissioned);
  // Once per tick, after the estimate: stale, out of range or frozen fails the inclinometer
  // (only once the estimate runs, so start-up is not a failure).
  FaultDecision check_inclinometer(drivers::InclinometerStatus status, bool frozen,
                                   bool estimate_started, bool commissioned);
  // Once per tick: the bus watch's action, its state and reason.
  FaultDecision on_bus(BusAction action, drivers::BusState state, const char* reason);
  // Once per tick: the button inputs.
  ButtonsDecision on_buttons(const ButtonInputs& in);

  // The operator's fault reset, in two steps around Supervisor::operator_fault_reset: the
  // monitor's own refusal first (null: none), then the answer with the supervisor's refusal
  // (null: accepted).
  const char* fault_reset_refusal(const FaultResetInputs& in) const;
  FaultResetAnswer answer_fault_reset(const char* refused, bool inclinometer_healthy);
  // A fault reset while the supervisor is in neither fault nor stopped, with the inclinometer
  // latched failed: in ready (crane at rest, drive enabled) it clears the latch when the
  // inclinometer is healthy again (the axis leaves the fallback; the drive stays enabled), else
  // it is refused naming why; anywhere else (the cart moving) it is refused, since switching
  // from the open-loop fallback to closed loop in motion is not wanted.
  FaultResetAnswer answer_inclinometer_reset(bool ready, const FaultResetInputs& in);

  bool inclinometer_failed() const { return status_.inclinometer_failed; }
  const char* inclinometer_reason() const { return status_.inclinometer_reason; }
  const FaultStatus& status() const { return status_; }

 private:
  FaultDecision fail_inclinometer(const char* reason);
  const char* lose_buttons(const char* reason);

  FaultMonitorConfig config_;
  bool fallback_present_ = false;
  FaultStatus status_{};
  std::array<bool, 128> operational_seen_{};  // per node id: operational since commissioning
  bool drive_rebooted_ = false;
  bool io_lost_ = false;        // the I/O module's heartbeat said so; until it recovers
  bool buttons_armed_ = false;  // armed once both buttons are seen released
  bool both_pressed_ = false;
};

}  // namespace antisway::core
