#pragma once
// The daemon's supervisor: a pure state machine (no I/O, no clock, no allocation) over
//   start-up -> commissioning -> ready -> operating <-> ready -> stopping -> stopped, and fault.
//  - commissioning: SDO plans run (outside the loop); once they succeeded the loop sends process
//    data and the CiA 402 EnableSequencer brings the drive to Operation enabled -> ready. Each
//    wait for the drive (a step of the enable sequence, a fault reset, the quick stop, the
//    disable) has a timeout in seconds, whatever the tick rate; one that runs out names the state
//    awaited and the statusword last seen.
//  - ready: drive enabled, the scheme holds the cart at zero velocity (reference 0).
//  - operating: a button is pressed, the operator reference (6) drives the cart; back to ready
//    once no button is pressed and the crane is at rest.
//  - stopping: controlled stop, reference 0 through the anti-sway scheme until cart and sway are
//    at rest for a hold time, then the drive is disabled (-> stopped). If that takes longer than
//    stop_timeout_s, or the force stays non-finite, or no MPC plan arrives for too long, the
//    drive's own quick stop ramps the cart down instead.
//  - fault: drive fault, the drive's heartbeat lost, an EMCY of the drive, commissioning failed,
//    the drive did not enable, bus-off, too many loop overruns. A drive that still shows
//    Operation enabled gets the CiA 402 quick stop (it ramps the cart down by its own quick-stop
//    deceleration), then voltage is disabled; a coasting cart is the last resort, not the first.
//    Latched: only the operator's fault reset (operator_fault_reset) leaves it, through the
//    enable sequence again (which sends the CiA 402 fault-reset edge when the drive needs it).
//    kStopped (a controlled stop that someone other than the operator asked for) is left the same
//    way.
// Trouble in the other nodes (inclinometer, I/O module) does not fault the drive: the loop
// decides (degraded open-loop motion, buttons read released, or a controlled stop).
// Every transition goes to the event sink with its reason (a string literal).

#include <array>
#include <cstdint>
#include <optional>

#include "daemon/core/core_events.hpp"
#include "daemon/core/once_texts.hpp"
#include "drivers/devices/cia402_state.hpp"

namespace antisway::core {

enum class SupervisorState : std::uint8_t {
  kStartUp,
  kCommissioning,
  kReady,
  kOperating,
  kStopping,
  kStopped,
  kFault,
  kJogging,  // the bring-up jog (JogSession) moves the cart, anti-sway off; from and to kReady
};
const char* to_string(SupervisorState state);

// How the stop proceeds inside kStopping.
enum class StopPhase : std::uint8_t { kNone, kControlled, kQuickStop, kDisabling };
const char* to_string(StopPhase phase);

struct SupervisorConfig {
  // "At rest", for a scheme without its own rule (SupervisorTick::scheme_at_rest):
  // cart velocity and sway amplitude below their limits for at_rest_hold_s. The sway
  // amplitude sqrt(theta^2 + (theta_dot / omega)^2) does not depend on the phase of the swing,
  // so a swinging payload passing through theta = 0 is not taken for one at rest. The default
  // limit is what the paper's tuning leaves on the paper's crane, where 150 N of Coulomb
  // friction holds the cart while a sway of about 2 deg decays by rope damping alone.
  double at_rest_velocity_mps = 0.01;
  double at_rest_sway_amplitude_rad = 0.035;  // 2 deg
  double pendulum_omega_rad_s = 2.557;        // sqrt(g / l) of the crane (l = 1.5 m)
  double at_rest_hold_s = 0.5;
  double stop_timeout_s = 20.0;               // controlled stop -> quick stop
  double disable_timeout_s = 1.0;             // disable voltage -> the drive shows it, else fault
  double quick_stop_timeout_s = 5.0;          // quick stop -> disable voltage regardless
  unsigned max_nonfinite_ticks_in_stop = 10;  // consecutive, then quick stop
  double plan_expired_quick_stop_s = 0.5;     // plans missing this long while stopping
  double fault_quick_stop_timeout_s = 5.0;    // fault with the drive enabled: quick stop this long
  // The enable sequence after commissioning or the operator's fault reset, in seconds whatever
  // the tick rate (EnableSequencer): each state of the way within step_timeout_s, the whole
  // within sequence_timeout_s, a fault-reset edge held until the drive leaves Fault, at most
  // fault_reset_timeout_s, max_fault_resets times.
  drivers::cia402::EnableSequencer::Options enable{};
};

// What the loop knows each tick.
struct SupervisorTick {
  std::int64_t now_ns = 0;
  bool have_drive_status = false;
  std::uint16_t statusword = 0;
  bool button_pressed = false;  // forward or backward (combined: both = none)
  double cart_velocity_mps = 0.0;
  double theta_rad = 0.0;
  double theta_dot_rad_s = 0.0;
  bool plan_expired = false;  // MPC schemes: no usable plan for too long
  // The running scheme's own at-rest rule (ControllerScheme::at_rest), when it has one: then
  // "at rest" is that rule with the cart under at_rest_velocity_mps, and the sway-amplitude limit
  // below is not used. std::nullopt: the supervisor's own rule.
  std::optional<bool> scheme_at_rest;
  // The sway mode now, sqrt(g / l) of a hoist's measured rope; 0: SupervisorConfig's.
  double pendulum_omega_rad_s = 0.0;
};

// What the loop does this tick.
struct SupervisorCommand {
  bool cyclic = false;              // send RPDO1 + SYNC (after commissioning)
  bool run_scheme = false;          // the controller's force; otherwise zero set-points
  bool operator_reference = false;  // buttons drive the reference; otherwise it is 0
  bool jog = false;                 // the jog's set-point goes to the drive (run_scheme false)
  std::uint16_t controlword = drivers::cia402::controlword::kDisableVoltage;
  SupervisorState state = SupervisorState::kStartUp;
};

class Supervisor {
 public:
  // `events` may be null. Throws std::invalid_argument for non-positive times.
  explicit Supervisor(const SupervisorConfig& config = {}, EventSink* events = nullptr);

  // Outside the loop (the thread that commissions, before the loop runs).
  void begin_commissioning(std::int64_t now_ns);
  void commissioning_finished(std::int64_t now_ns, bool ok, const char* reason);

  // From the loop (or a thread that forwards a signal through an atomic flag into the loop).
  void request_stop(std::int64_t now_ns, const char* reason);
  void fault(std::int64_t now_ns, const char* reason);
  // A fault of the daemon itself while the drive and the sensors still work (e.g. an overrun
  // burst): a controlled stop first (no sway from the reaction), then kFault with `reason`.
  // Outside ready/operating/stopping it is fault() at once.
  void fault_after_stop(std::int64_t now_ns, const char* reason);
  // The scheme's force was not finite this tick (it was replaced by zero before the bus).
  void force_not_finite(std::int64_t now_ns);
  // The operator acknowledged (antiswayctl fault-reset): from kFault or kStopped back through the
  // enable sequence to kReady. The caller checks first that the cause is gone (nodes alive, bus
  // up). Returns false, with the reason, in any other state or before commissioning.
  bool operator_fault_reset(std::int64_t now_ns, const char*& refused_reason);
  // The bring-up jog: only from kReady (drive enabled, crane at rest, no button pressed); false
  // with the reason otherwise. end_jog() goes back to kReady, or (`quick_stop`) through the
  // drive's quick stop to kStopped, so that a scheme never runs on feedback the jog found wrong.
  bool begin_jog(std::int64_t now_ns, const char*& refused_reason);
  void end_jog(std::int64_t now_ns, const char* reason, bool quick_stop);

  SupervisorCommand step(const SupervisorTick& in);

  SupervisorState state() const { return state_; }
  StopPhase stop_phase() const { return stop_phase_; }
  const char* last_reason() const { return last_reason_; }
  std::int64_t last_transition_ns() const { return last_transition_ns_; }
  unsigned transitions() const { return transitions_; }
  bool commissioned() const { return commissioned_; }

 private:
  void enter(SupervisorState next, std::int64_t now_ns, const char* reason);
  void enter_stop_phase(StopPhase phase, std::int64_t now_ns, const char* reason);
  bool at_rest(const SupervisorTick& in);
  bool drive_failed(const SupervisorTick& in, bool enabled_expected);
  std::uint16_t fault_controlword(const SupervisorTick& in) const;
  SupervisorCommand step_commissioning(const SupervisorTick& in);
  SupervisorCommand step_stopping(const SupervisorTick& in);

  // A reason naming a wait for the drive that ran out: "<what> within <timeout_s> s (last
  // statusword 0x.... '<state>')<then>"; `fallback` once the texts are used up.
  const char* wait_reason(const char* fallback, const char* what, double timeout_s,
                          const SupervisorTick& in, const char* then = "");

  SupervisorConfig config_;
  EventSink* events_;
  drivers::cia402::EnableSequencer sequencer_;
  SupervisorState state_ = SupervisorState::kStartUp;
  StopPhase stop_phase_ = StopPhase::kNone;
  bool commissioned_ = false;
  std::int64_t phase_since_ns_ = 0;
  bool resting_ = false;
  std::int64_t rest_since_ns_ = 0;
  unsigned nonfinite_ticks_ = 0;
  bool nonfinite_this_tick_ = false;
  bool plan_missing_ = false;
  std::int64_t plan_missing_since_ns_ = 0;
  std::int64_t fault_since_ns_ = 0;
  const char* fault_after_stop_ = nullptr;  // the fault that the running stop ends in
  const char* last_reason_ = "";
  std::int64_t last_transition_ns_ = 0;
  unsigned transitions_ = 0;
  // The CiA 402 state names in fixed reasons come from drivers' to_string.
  std::array<char, 48> enabled_reason_{};  // "drive in Operation enabled"
  // Failures are latched until the operator resets: 32 texts are many resets' worth.
  OnceTexts<32, 160> texts_;
};

}  // namespace antisway::core
