#pragma once
// From the daemon's configuration and the commissioning reports to the loop's configuration:
// what antiswayd and the lockstep harness both build after commissioning, so the two assemble
// RtCycle and Supervisor the same way.

#include <memory>
#include <vector>

#include "control/fallback_scheme.hpp"
#include "daemon/config/can_config.hpp"
#include "daemon/config/controller_config.hpp"
#include "daemon/config/daemon_config.hpp"
#include "daemon/core/estimator_handover.hpp"
#include "daemon/core/estimator_retuner.hpp"
#include "daemon/core/rt_cycle.hpp"
#include "daemon/core/supervisor.hpp"
#include "drivers/devices/commissioning.hpp"

namespace antisway::core {

// The report of `node` among `reports`, or null.
const drivers::CommissioningReport* report_for(
    const std::vector<drivers::CommissioningReport>& reports, drivers::canopen::NodeId node);

// Device configurations (values the configuration leaves to the devices come from the reports),
// heartbeat watches, the master heartbeat, the operator reference speed and the plan selector
// (MPC period in PID periods, the MPC model for shifted plans). `max_shift_periods` is how many
// MPC periods a plan may be late before it counts as expired.
RtCycleConfig make_rt_cycle_config(const config::CanConfig& can,
                                   const config::ControllerConfig& controller,
                                   const std::vector<drivers::CommissioningReport>& reports,
                                   StateSource state_source = StateSource::kKalman,
                                   int max_shift_periods = 4);

// The hoist axis from the `hoist` section at the cycle's period (apply_safety then sets its
// enable sequence and feedback watch from the safety section, as the travel drive's).
HoistAxisConfig hoist_axis_config(const config::HoistCanConfig& hoist, double period_s);

// `base` with the pendulum frequency of the controller's model (the at-rest test of the stop).
SupervisorConfig make_supervisor_config(SupervisorConfig base,
                                        const config::ControllerConfig& controller);

// The `safety` section's settings of the loop (inclinometer reaction and watch, bus recovery)
// and of the supervisor (stop and at-rest limits, fault quick stop).
void apply_safety(const config::SafetyConfig& safety, RtCycleConfig& cycle);
void apply_safety(const config::SafetyConfig& safety, SupervisorConfig& supervisor);

// The open-loop fallback (ramp + ZV + the controller's PID) for a failed inclinometer or MPC.
std::unique_ptr<control::FallbackScheme> make_fallback(const config::ControllerConfig& controller,
                                                       const config::SafetyConfig& safety);

// The loop's Kalman filter (and the fallback's shaper) retuned for the rope: the one a hoist
// measures (measured_rope, whatever the scheme), or else the one found from the swing when the
// scheme plans with it (antisway with adapt_rope_length); at antisway's rope_update_share; both
// null otherwise. Wire it with MpcStage::set_retuner and RtCycle::set_estimator_handover; it
// must outlive the loop (it frees the filters it built).
struct EstimatorRetuning {
  std::unique_ptr<EstimatorHandover> handover;
  std::unique_ptr<EstimatorRetuner> retuner;
};
EstimatorRetuning make_estimator_retuning(const control::SchemeConfig& scheme,
                                          const control::EstimatorConfig& estimator_config,
                                          const control::StateEstimator& estimator,
                                          bool measured_rope = false);

}  // namespace antisway::core
