#pragma once
// One controlled axis of the crane: the state estimate from its drive's feedback and its
// inclinometer's reading (Kalman StateEstimator, retuned filters taken over from an
// EstimatorHandover, RopeLengthEstimator, InclinometerWatch, SyncAnswers for the feedback's
// freshness), the MPC plan it runs on (PlanSelector), and its ControllerScheme with the open-loop
// FallbackScheme taking over (inclinometer failed, no usable plan) and the restart after a fault
// reset. It sees no bus and no supervisor: the caller gives it its devices' readings and the
// supervisor's command as plain inputs and sends what it returns, so a second horizontal axis or
// the hoist is a second instance.
//
// A tick is two calls, because the supervisor's command needs this tick's estimate:
//   estimate(measurements) -> the state;   [fault rules, supervisor step]
//   update(demand)         -> the state snapshot to the axis's MPC, the newest plan from it,
//                             force / velocity reference for the drive.
// What the caller logs comes back in the results (no event sink here). Neither call allocates,
// locks, logs or throws. The scheme is reset by its owner before the loop starts (its MPC side
// may run on another thread), so the axis never resets it but after a fault reset.

#include <cstdint>
#include <optional>

#include "control/controller_scheme.hpp"
#include "control/fallback_scheme.hpp"
#include "control/rope_length_estimator.hpp"
#include "control/state_estimator.hpp"
#include "daemon/core/estimator_handover.hpp"
#include "daemon/core/inclinometer_watch.hpp"
#include "daemon/core/plan_selector.hpp"
#include "daemon/core/slope_age.hpp"
#include "daemon/core/state_snapshot.hpp"
#include "daemon/core/sync_answers.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"

namespace antisway::core {

// Which state the controller gets.
enum class StateSource : std::uint8_t {
  kKalman,    // the Kalman estimate of all four states (default)
  kMeasured,  // measured position, velocity and theta; only theta_dot (never measured) estimated
};

struct AxisControllerConfig {
  // CST: the drive gets the scheme's force; CSV: its velocity reference and the feedforward
  // force as torque offset.
  drivers::cia402::Mode drive_mode = drivers::cia402::Mode::kCyclicSynchronousTorque;
  StateSource state_source = StateSource::kKalman;
  PlanSelectorConfig plan;  // period_ticks = MPC period / PID period
  InclinometerWatchConfig inclinometer_watch;
  control::RopeLengthEstimatorConfig rope;
  std::uint64_t feedback_forgive_ticks = 5;  // SyncAnswers
};

// The axis's devices as of this tick.
struct AxisMeasurements {
  std::int64_t now_ns = 0;
  drivers::DriveFeedback drive{};
  drivers::InclinometerReading theta{};
  // Latched by the fault rules: a failed inclinometer is not believed before a fault reset.
  bool inclinometer_failed = false;
  // PID periods since the last tick (> 1: the tick came late): the estimate is carried through
  // them with the force the drive held.
  int elapsed_periods = 1;
};

struct AxisEstimate {
  control::State state = control::State::Zero();  // what the controller gets
  bool started = false;    // false until the first complete feedback (then the state is zero)
  bool restarted = false;  // the estimate was not finite: restarted from the measurements
  bool inclinometer_frozen = false;
  bool theta_new = false;  // a usable inclinometer sample arrived for this tick
};

// What the axis is asked to do this tick.
struct AxisDemand {
  std::int64_t now_ns = 0;
  std::uint64_t tick = 0;  // the loop's tick count (plans belong to ticks)
  double reference_mps = 0.0;
  bool run_scheme = false;  // the supervisor's command: otherwise zero set-points
  // For the snapshot only (the MPC side reports them): the buttons and the supervisor's state.
  bool forward = false, backward = false;
  SupervisorState supervisor = SupervisorState::kStartUp;
  // PID periods since the last tick: a late tick runs the scheme (or the fallback) once for each,
  // the plan's sub-step advancing, so that its integrators, shaper and reference see the time that
  // passed; the set-point of the last one goes to the drive.
  int elapsed_periods = 1;
  // The rope a hoist measures (its last plausible length); 0: no hoist, the configured rope or
  // the one found from the swing. Once given, the last one holds (a hoist fault's controlled
  // stop runs on the last plausible rope).
  double rope_length_m = 0.0;
  double rope_speed_mps = 0.0;  // the hoist's measured rope speed with it (> 0 pays out)
};

struct AxisOutput {
  double force_n = 0.0;                 // to the drive (CST: target torque; CSV: torque offset)
  double force_ff_n = 0.0;              // the MPC feedforward part (0 when not finite)
  double velocity_reference_mps = 0.0;  // CSV target velocity (or the PID's set-point)
  SelectedPlan plan{};
  // For the caller's log and supervisor, in this order:
  bool plan_rejected = false;  // a plan arrived that the selector did not take
  control::SolveStatus rejected_status = control::SolveStatus::kNotSolved;
  bool plan_choice_changed = false;        // plan.choice differs from the last tick's
  const char* stop_request = nullptr;      // ask the supervisor for a controlled stop
  const char* fallback_engaged = nullptr;  // the fallback took over this tick, for this reason
  bool nonfinite = false;  // the scheme's set-point was not finite: replaced (tell the supervisor)
  double nonfinite_force_n = 0.0, nonfinite_velocity_mps = 0.0;  // what it was
};

struct AxisCounters {
  std::uint64_t nonfinite_caught = 0;
  std::uint64_t shifted_plan_ticks = 0, expired_plan_ticks = 0;
  // Plans taken, and those of them that reached the loop later than the tick after their first
  // tick (one tick is the MPC thread's routine hand-over; inline plans come on their own tick).
  std::uint64_t plans_taken = 0, late_plans_taken = 0;
  std::uint64_t estimator_resets = 0;
  std::uint64_t estimator_retunes = 0;  // Kalman filters taken over for another rope
  // Ticks without both drive TPDOs of the last SYNC (none new, or only an earlier SYNC's): the
  // estimate predicted only.
  std::uint64_t stale_feedback_ticks = 0;
  // Of those, the ticks on which answers came that could not be used: an earlier SYNC's, or one
  // TPDO of the pair (a slow drive or machine, a lost frame).
  std::uint64_t old_feedback_ticks = 0;
  // Times the answer count started again from the present (a drive TPDO taken as lost).
  std::uint64_t feedback_recounts = 0;
  std::uint64_t degraded_ticks = 0;
  // Slopes that answered an earlier SYNC than the drive's pair (SlopeAge, by their receive stamps):
  // corrected at their age, or not used when older than the filter's history; the most SYNCs
  // behind seen (up to the history + 1).
  std::uint64_t aged_slopes = 0;
  std::uint64_t too_old_slopes = 0;
  std::uint64_t max_slope_age_periods = 0;
};

class AxisController {
 public:
  // The references must outlive the axis. Throws std::invalid_argument for a bad plan selector,
  // inclinometer watch, rope estimator or SyncAnswers configuration.
  // `snapshots` and `plans` are this axis's side of its MPC hand-over.
  AxisController(const AxisControllerConfig& config, control::ControllerScheme& scheme,
                 control::StateEstimator& estimator, SnapshotSink& snapshots, PlanSource& plans);

  // Before the loop runs (see RtCycle::set_fallback / set_estimator_handover).
  void set_fallback(control::FallbackScheme* fallback);
  void set_estimator_handover(EstimatorHandover* handover) { handover_ = handover; }

  // Device events as the frames arrive: the drive's TPDO1/TPDO2, a new slope of the
  // inclinometer, and a SYNC sent (the drive answers each with one TPDO1 and one TPDO2).
  void drive_answered(SyncAnswers::Channel channel) { sync_answers_.answer(channel); }
  void slope_arrived() { slope_fresh_ = true; }
  // time_ns: the tick's, on the clock of the frames' receive stamps.
  void sync_sent(std::int64_t time_ns) {
    sync_answers_.sync_sent();
    slope_age_.sync_sent(time_ns);
  }

  const AxisEstimate& estimate(const AxisMeasurements& in);
  AxisOutput update(const AxisDemand& in);

  // The fault rules found the inclinometer failed: the fallback (if any) takes over, bumplessly,
  // on the next tick that runs a scheme.
  void request_fallback(const char* reason) {
    if (fallback_) fallback_pending_ = reason;
  }
  // A fault reset was accepted: the scheme restarts at rest from the measured state; with the
  // inclinometer believed again the fallback is left (and its frozen watch forgotten), else a
  // fallback that drove is engaged again (for `inclinometer_reason`).
  void restart_after_fault_reset(bool inclinometer_cleared, const char* inclinometer_reason);
  // Something else drove the cart (the bring-up jog): the scheme restarts at rest from the
  // measured state on the next tick that runs it.
  void restart_scheme() { restart_scheme_ = true; }

  // For the supervisor: the running scheme's at-rest rule (none while the fallback drives or
  // before the scheme ticked), and whether the plan expired on the last tick.
  std::optional<bool> scheme_at_rest() const;
  bool plan_expired() const { return last_plan_expired_; }
  bool has_fallback() const { return fallback_ != nullptr; }

  bool started() const { return estimate_.started; }
  bool degraded() const { return degraded_; }
  const char* degraded_reason() const { return degraded_reason_; }
  bool inclinometer_frozen() const { return inclinometer_watch_.frozen(); }
  double last_force_n() const { return last_force_n_; }  // sent last tick
  double force_disturbance_n() const;                    // 0 before the estimate starts
  // The pendulum length the axis plans with: the hoist's, else the swing's estimate (the
  // configured rope until it has one).
  double rope_length_m() const {
    return rope_measured_m_ > 0.0 ? rope_measured_m_ : rope_.length_m();
  }
  double rope_measured_m() const { return rope_measured_m_; }  // 0: no hoist
  double rope_estimated_m() const { return rope_.has_estimate() ? rope_.length_m() : 0.0; }
  double rope_filter_m() const { return rope_filter_m_; }  // the Kalman filter's rope
  const AxisCounters& counters() const { return counters_; }

 private:
  void take_retuned_estimator();
  void publish_snapshot(const AxisDemand& in);
  control::TickOutput run_scheme(const AxisDemand& in, AxisOutput& o);

  AxisControllerConfig config_;
  control::ControllerScheme& scheme_;
  control::StateEstimator* estimator_;  // the daemon's, or one retuned for the rope
  EstimatorHandover* handover_ = nullptr;
  SnapshotSink& snapshots_;
  PlanSource& plans_;
  control::FallbackScheme* fallback_ = nullptr;
  PlanSelector plan_selector_;
  InclinometerWatch inclinometer_watch_;
  control::RopeLengthEstimator rope_;
  SyncAnswers sync_answers_;
  SlopeAge slope_age_;  // sized by the estimator's history of slope ages

  // take()'s buffer, kept so that a tick does not clear a whole plan (kilobytes) on its stack.
  PlanMessage plan_in_{};
  AxisEstimate estimate_{};
  AxisMeasurements measured_{};  // this tick's
  double rope_filter_m_ = 0.0;
  double rope_measured_m_ = 0.0;            // the hoist's, 0 until it gives one
  double rope_speed_mps_ = 0.0;             // the hoist's with it
  double rope_followed_m_ = 0.0;            // what the tick side and the fallback were told
  bool slope_fresh_ = false;                // a slope arrived since the last tick
  const char* fallback_pending_ = nullptr;  // engage the fallback on the next scheme tick
  bool restart_scheme_ = false;             // after a fault reset
  bool degraded_ = false;                   // the fallback drives
  const char* degraded_reason_ = "";
  bool scheme_ran_ = false;  // the scheme has ticked (its at-rest rule means something)
  bool last_plan_expired_ = false;
  PlanChoice last_plan_choice_ = PlanChoice::kNone;
  double force_average_n_ = 0.0;  // the set-point force, averaged over about 0.2 s
  double last_force_n_ = 0.0;
  AxisCounters counters_{};
};

}  // namespace antisway::core
