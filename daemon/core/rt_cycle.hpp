#pragma once
// One tick of the daemon's 1 kHz loop, with time passed in (no thread, no clock inside), so the
// same code runs in the real-time thread, in lockstep tests and offline. RtCycle owns the bus
// side and only orchestrates; the rules live in its parts:
//   1. drain the received frames; route_frame (drivers/canopen/frame_router) names each one's
//      service: heartbeats (and their timeouts) and EMCYs go to the FaultMonitor, PDOs to the
//      CiA 402 drive, CiA 410 inclinometer and CiA 401 buttons; the bus watch, the buttons and
//      the operator's stop / fault reset go to the FaultMonitor too;
//   2. the axis estimates its state (AxisController::estimate); the FaultMonitor checks the
//      inclinometer (stale, out of range, frozen);
//   3. the supervisor's command for this tick (controlword, whether the scheme runs, whether the
//      buttons drive the reference), the operator reference (6);
//   4. the axis publishes its state snapshot, runs its scheme on the newest MPC plan, or the
//      fallback (AxisController::update); a non-finite set-point never reaches the bus (zero
//      force, controlled stop request);
//   5. frames a full transmit queue (ENOBUFS) kept from the last tick, in order; then RPDO1
//      (CST: target torque from the force; CSV: target velocity from the velocity reference and
//      torque offset from the feedforward), SYNC and the master heartbeat when due.
// The FaultMonitor's decisions (fault, controlled stop, NMT start, fallback, buttons lost) are
// applied here, in the order the rules give them. Failures the loop reacts to itself (the fault
// table of the README):
//  - the inclinometer silent (heartbeat or PDOs), frozen (InclinometerWatch) or out of range:
//    latched; the open-loop fallback (rate-limited, ZV-shaped reference into the velocity loop)
//    takes over bumplessly, and per `on_inclinometer_fault` the operator goes on driving on it
//    (degraded) or a controlled stop runs on it;
//  - no usable MPC plan (after the shifted plan ran out): the fallback takes over and a
//    controlled stop runs on it;
//  - the I/O module lost (heartbeat, stale PDOs): the buttons read released, so the cart stops
//    as after a release; they count again only after both were seen released;
//  - CAN error-passive / bus-off (BusWatch): controlled stop or fault, recovery with back-off.
// Without a fallback (set_fallback not called) the first two request a controlled stop on the
// main scheme instead.
// tick() does not allocate, lock (besides what the CanBus does), log or throw; what happens
// goes to the caller's EventSink. The scheme is reset by its owner before the loop starts (the
// MPC side of it may be running on another thread, so the loop never resets it).

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "common/rt/seqlock.hpp"
#include "control/controller_scheme.hpp"
#include "control/fallback_scheme.hpp"
#include "control/rope_length_estimator.hpp"
#include "control/state_estimator.hpp"
#include "daemon/core/axis_controller.hpp"
#include "daemon/core/bus_watch.hpp"
#include "daemon/core/core_events.hpp"
#include "daemon/core/estimator_handover.hpp"
#include "daemon/core/fault_monitor.hpp"
#include "daemon/core/hoist_axis.hpp"
#include "daemon/core/inclinometer_watch.hpp"
#include "daemon/core/jog_session.hpp"
#include "daemon/core/plan_selector.hpp"
#include "daemon/core/speed_guard.hpp"
#include "daemon/core/state_snapshot.hpp"
#include "daemon/core/supervisor.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/can/tx_retry_queue.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/canopen/sync.hpp"
#include "drivers/canopen/sync_pdo_age.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"
#include "drivers/devices/operator_inputs.hpp"

namespace antisway::core {

struct HeartbeatWatchEntry {
  drivers::canopen::NodeId node = 0;
  std::uint64_t timeout_ns = 0;
};

struct RtCycleConfig {
  drivers::Cia402DriveConfig drive;
  drivers::Cia410InclinometerConfig inclinometer;
  drivers::Cia401InputsConfig inputs;  // unused when external buttons are given
  drivers::canopen::NodeId master_node = 127;
  std::uint64_t master_heartbeat_period_ns = 100'000'000;  // 0 = no master heartbeat
  std::vector<HeartbeatWatchEntry> heartbeat_watches;
  std::uint8_t sync_counter_overflow = 0;
  double reference_speed_mps = 1.0;  // alpha of (6)
  StateSource state_source = StateSource::kKalman;
  PlanSelectorConfig plan;  // period_ticks = MPC period / PID period
  InclinometerFaultReaction on_inclinometer_fault = InclinometerFaultReaction::kZvOpenLoop;
  InclinometerWatchConfig inclinometer_watch;
  BusWatchConfig bus_watch;
  std::size_t tx_retry_capacity = 32;  // frames kept after ENOBUFS for the next tick
  // The rope length from the swing (measured angle and velocity), for the plan and the status.
  control::RopeLengthEstimatorConfig rope;
  // Ticks of drive answers that keep arriving one SYNC behind before the loop takes it for a lost
  // frame and counts from the present again (SyncAnswers).
  std::uint64_t feedback_forgive_ticks = 5;
  // The bring-up jog (antiswayctl jog); its drive mode is the drive's.
  JogConfig jog;
  // Speed supervision and the last clamp of every set-point (limits, safety.overspeed_*).
  SpeedGuardConfig speed_guard;
  // The drive's TPDO1 missing for this long and as many SYNCs while the drive is enabled is a
  // fault (safety.drive_feedback_stale_s): the loop would otherwise drive on its prediction alone
  // until the heartbeat consumer notices (a drive whose transmitter died still obeys RPDO1).
  // 0: off; not given: kDriveFeedbackStalePeriods loop periods.
  std::optional<std::uint64_t> drive_feedback_stale_after_ns;
  static constexpr int kDriveFeedbackStalePeriods = 20;
  // The hoist, the second motion (the `hoist` section); none: the fixed rope, as before.
  std::optional<HoistAxisConfig> hoist;
  // A late tick (the thread woke periods late and skipped them) catches up at most this many
  // periods of the estimator's prediction and the scheme (PID, shaper, plan sub-steps); a longer
  // stall counts as this long for them (the tick count and the timeouts still see all of it).
  int max_catch_up_periods = 48;
  // false: every tick counts one period however late it comes (the loop before it caught up),
  // for a simulated plant that steps once per SYNC (rt.catch_up_late_ticks).
  bool catch_up_late_ticks = true;
};

// The axis's counters (AxisCounters: plans, estimator, feedback freshness, non-finite
// set-points, degraded ticks) and the loop's own.
struct RtCycleCounters : AxisCounters {
  std::uint64_t ticks = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t unclaimed_frames = 0;
  std::uint64_t malformed_frames = 0;
  std::uint64_t rpdo_sent = 0, syncs_sent = 0, heartbeats_sent = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t saturated_setpoints = 0;
  std::uint64_t emcys = 0;
  std::uint64_t both_buttons_ticks = 0;
  std::uint64_t clamped_setpoints = 0;  // set-points clipped to the configured limits
  // Ticks that came one or more periods late, and the periods they caught up (a stall beyond
  // max_catch_up_periods counts as that many).
  std::uint64_t late_ticks = 0, caught_up_periods = 0;
};

// The loop's view of what is wrong, for `antiswayctl status` (any thread reads it through
// RtCycle::health()). Texts are string literals. The fault monitor's part (FaultStatus:
// inclinometer failed, buttons lost, bus state and reason, last EMCY, fault resets), then the
// axis's and the bus side's.
struct CycleHealth : FaultStatus {
  bool degraded = false;  // the open-loop fallback drives (no sway feedback)
  const char* degraded_reason = "";
  unsigned bus_recovery_attempts = 0;
  std::uint64_t tx_queued = 0, tx_retried = 0, tx_dropped = 0;
  double rope_configured_m = 0.0;  // the controller's model
  double rope_estimated_m = 0.0;   // RopeLengthEstimator's last estimate; 0: none yet
  double rope_filter_m = 0.0;      // the rope the Kalman filter runs with (configured first)
  // The last heartbeat of each node the loop watches: its NMT state byte (kNoHeartbeat before
  // the first) and its time on the loop's clock (0 before the first).
  static constexpr std::uint8_t kNoHeartbeat = 0xFF;
  struct NodeHeartbeat {
    std::uint8_t nmt_state = kNoHeartbeat;
    std::uint64_t last_heartbeat_ns = 0;
  };
  NodeHeartbeat drive_heartbeat, inclinometer_heartbeat, io_heartbeat;
  JogReport jog{};  // the last jog asked for (id 0: none yet)
  struct Hoist {
    bool present = false;  // the configuration has a hoist
    HoistState state = HoistState::kOff;
    bool rope_valid = false;
    double rope_length_m = 0.0;  // the last plausible measured length
    double rope_speed_mps = 0.0;
    double reference_mps = 0.0;
    control::HoistLimit limit = control::HoistLimit::kNone;
    const char* last_fault = "";
    NodeHeartbeat heartbeat;
  };
  Hoist hoist;
};

// What the last tick did.
struct RtCycleOutput {
  std::uint64_t tick = 0;
  SupervisorState state = SupervisorState::kStartUp;
  std::uint16_t controlword = 0;
  bool sent_process_data = false;
  double reference_mps = 0.0;
  double force_n = 0.0;                 // as encoded (CST: target torque; CSV: torque offset)
  double force_ff_n = 0.0;              // the MPC feedforward part
  double velocity_reference_mps = 0.0;  // CSV target velocity (or the PID's set-point)
  PlanChoice plan = PlanChoice::kNone;
  int substep = 0;
  control::State state_used = control::State::Zero();
  double rope_length_m = 0.0;  // the pendulum the controller used (a hoist's rope, or the model's)
};

class RtCycle {
 public:
  // All references must outlive the cycle. `external_buttons` (e.g. GpioInputs) replaces the
  // CiA 401 module when not null. Throws std::invalid_argument for bad device configurations,
  // or for velocity mode (CSV) with the standard MPC scheme, which has no velocity reference.
  RtCycle(const RtCycleConfig& config, drivers::CanBus& bus, control::ControllerScheme& scheme,
          control::StateEstimator& estimator, Supervisor& supervisor, SnapshotSink& snapshots,
          PlanSource& plans, EventSink& events,
          drivers::OperatorInputs* external_buttons = nullptr);

  void tick(std::int64_t now_ns);

  // Any thread, async-signal-safe: the next tick requests a controlled stop, with this reason (a
  // string literal) for the supervisor's log.
  void request_stop(const char* reason_literal = "stop requested (signal)") noexcept {
    stop_reason_.store(reason_literal, std::memory_order_relaxed);
    stop_requested_.store(true, std::memory_order_release);
  }
  // Any thread: the operator's fault reset; the next tick checks that the cause is gone and
  // answers in health().last_fault_reset (fault_resets_accepted/refused count up).
  void request_fault_reset() noexcept {
    fault_reset_requested_.store(true, std::memory_order_relaxed);
  }
  // One thread (the control socket's): the bring-up jog; the next tick starts or refuses it and
  // health().jog answers for `request.id` (a new id each time, > 0).
  void request_jog(const JogRequest& request) noexcept {
    jog_request_.write(request);
    jog_requested_id_.store(request.id, std::memory_order_release);
  }
  // Before the loop runs: the open-loop fallback for a failed inclinometer or MPC. Its reset()
  // is called here; engage() when it takes over.
  void set_fallback(control::FallbackScheme* fallback);
  // Before the loop runs: take over Kalman filters retuned for the rope found from the swing
  // (EstimatorRetuner on the MPC thread), with the estimate as it stands; the fallback's ZV
  // shaper is retuned with them while it does not drive.
  void set_estimator_handover(EstimatorHandover* handover) {
    axis_.set_estimator_handover(handover);
  }
  CycleHealth health() const noexcept { return health_.read(); }
  // The RT thread reports a late wake-up (goes to the event sink).
  void note_overrun(std::int64_t now_ns, std::uint64_t missed_periods, std::int64_t late_ns);

  // One received frame (tick() calls this; commissioning may feed frames it pumped).
  void dispatch(const drivers::CanFrame& frame, std::int64_t now_ns);

  const RtCycleOutput& output() const { return output_; }
  const RtCycleCounters& counters() const { return counters_; }
  const drivers::Cia402Drive& drive() const { return drive_; }
  const drivers::Cia410Inclinometer& inclinometer() const { return inclinometer_; }
  drivers::Cia410Inclinometer& inclinometer() { return inclinometer_; }
  const drivers::canopen::HeartbeatConsumer& heartbeats() const { return heartbeats_; }
  drivers::ButtonState buttons() const { return buttons_; }
  bool estimate_started() const { return axis_.started(); }

 private:
  void push(EventKind kind, std::int64_t now_ns, const char* reason, std::uint32_t code = 0,
            std::uint8_t node = 0, double a = 0.0, double b = 0.0) noexcept;
  void apply(const FaultDecision& d, std::int64_t now_ns);
  void on_heartbeat_event(const drivers::canopen::HeartbeatEvent& e, std::int64_t now_ns);
  void on_emcy_frame(const drivers::CanFrame& frame, std::int64_t now_ns);
  bool claimed_by_devices(const drivers::CanFrame& frame, std::int64_t now_ns);
  void check_heartbeats(std::int64_t now_ns);
  void watch_bus(std::int64_t now_ns);
  drivers::ButtonState read_buttons(std::uint64_t now_ns);
  void handle_fault_reset(std::int64_t now_ns);
  int elapsed_periods(std::int64_t now_ns);
  void check_speed(std::int64_t now_ns, const drivers::DriveFeedback& fb);
  void check_drive_feedback(std::int64_t now_ns);
  void tick_hoist(std::int64_t now_ns, int periods);
  void handle_jog_request(std::int64_t now_ns, const drivers::DriveFeedback& fb,
                          const control::State& x);
  void run_jog(std::int64_t now_ns, const SupervisorCommand& cmd, const drivers::DriveFeedback& fb,
               const drivers::InclinometerReading& theta, bool theta_new, AxisOutput& out);
  void jog_event(std::int64_t now_ns);
  void log_axis(const AxisOutput& out, std::int64_t now_ns);
  void transmit(const SupervisorCommand& cmd, const AxisOutput& out, std::int64_t now_ns);
  void send(const drivers::CanFrame& frame, std::int64_t now_ns);
  void publish_health();

  RtCycleConfig config_;
  drivers::CanBus& bus_;
  Supervisor& supervisor_;
  EventSink& events_;
  drivers::OperatorInputs* external_buttons_;

  drivers::Cia402Drive drive_;
  drivers::Cia410Inclinometer inclinometer_;
  drivers::Cia401Inputs inputs_;
  drivers::canopen::HeartbeatConsumer heartbeats_;
  drivers::canopen::SyncProducer sync_;
  drivers::canopen::HeartbeatProducer master_heartbeat_;
  BusWatch bus_watch_;
  drivers::TxRetryQueue tx_;
  FaultMonitor monitor_;
  AxisController axis_;
  rt::Seqlock<CycleHealth> health_;
  CycleHealth h_{};  // the loop's copy, published each tick

  std::atomic<bool> stop_requested_{false};
  std::atomic<const char*> stop_reason_{"stop requested (signal)"};
  std::atomic<bool> fault_reset_requested_{false};
  JogSession jog_;
  SpeedGuard speed_guard_;
  drivers::canopen::SyncPdoAge drive_feedback_age_;  // the drive's TPDO1, counted in SYNCs too
  bool drive_feedback_lost_ = false;                 // reported until a TPDO1 comes again
  std::optional<HoistAxis> hoist_;                   // with a `hoist` section
  HoistOutput hoist_out_{};                          // this tick's, sent with the SYNC
  bool hoist_started_ = false;                       // enabled once commissioning is done
  bool last_clamped_ = false;
  rt::Seqlock<JogRequest> jog_request_;
  std::atomic<std::uint32_t> jog_requested_id_{0};
  std::uint32_t jog_handled_id_ = 0;
  bool tx_full_reported_ = false;
  bool send_failing_ = false;
  // The loop's time in PID periods since its first tick (a late tick advances it by the periods
  // that passed): plans, their sub-steps and the MPC's due ticks count time, not calls.
  std::uint64_t tick_ = 0;
  std::int64_t period_ns_ = 1'000'000;
  std::int64_t grid_origin_ns_ = 0;  // the timer's grid: tick k is due at origin + k periods
  bool ticked_ = false;
  bool last_saturated_ = false;
  drivers::ButtonState buttons_{};
  RtCycleOutput output_{};
  RtCycleCounters counters_{};
};

}  // namespace antisway::core
