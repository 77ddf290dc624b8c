#include "daemon/core/daemon_assembly.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "daemon/config/can_plans.hpp"

namespace antisway::core {

const drivers::CommissioningReport* report_for(
    const std::vector<drivers::CommissioningReport>& reports, drivers::canopen::NodeId node) {
  for (const auto& report : reports) {
    if (report.node == node) return &report;
  }
  return nullptr;
}

RtCycleConfig make_rt_cycle_config(const config::CanConfig& can,
                                   const config::ControllerConfig& controller,
                                   const std::vector<drivers::CommissioningReport>& reports,
                                   StateSource state_source, int max_shift_periods) {
  RtCycleConfig c;
  c.drive = config::drive_config(can, report_for(reports, can.drive.node.node_id));
  c.inclinometer =
      config::inclinometer_config(can, report_for(reports, can.inclinometer.node.node_id));
  c.inputs = config::cia401_inputs_config(can);
  c.master_node = can.master_node_id;
  c.master_heartbeat_period_ns = std::uint64_t{can.master_heartbeat_ms} * 1'000'000u;
  for (const config::HeartbeatWatch& w : config::heartbeat_watches(can)) {
    c.heartbeat_watches.push_back({w.node, w.timeout_ns});
  }
  c.reference_speed_mps = controller.reference_speed_mps;
  c.state_source = state_source;
  const control::SchemeConfig& s = controller.scheme;
  c.plan.period_ticks = static_cast<int>(std::lround(s.mpc.period_s / s.pid.period_s));
  c.plan.max_shift_periods = max_shift_periods;
  c.plan.model = s.mpc.model;
  c.plan.substep_period_s = s.pid.period_s;
  c.rope.period_s = s.pid.period_s;
  c.rope.gravity_mps2 = s.mpc.model.gravity_mps2;
  c.rope.nominal_length_m = s.mpc.model.rope_length_m;
  c.rope.theta_delay_samples = controller.estimator.theta_delay_steps;
  // 50 ms of answers one SYNC behind (at least two ticks) before the loop takes it for a lost
  // frame: long against a late answer that catches up in a tick or two, short for the
  // estimate's prediction alone (a few millimetres at the paper's accelerations).
  c.feedback_forgive_ticks =
      static_cast<std::uint64_t>(std::max(2L, std::lround(0.05 / s.pid.period_s)));
  // The jog: the model's crane and limits; in torque mode the velocity loop's gains act on the
  // speed's magnitude, without the derivative (the magnitude has a kink at zero).
  c.jog.rope_length_m = s.mpc.model.rope_length_m;
  c.jog.gravity_mps2 = s.mpc.model.gravity_mps2;
  c.jog.moving_mass_kg = s.mpc.model.cart_mass_kg + s.mpc.model.payload_mass_kg;
  c.jog.cart_velocity_limit_mps =
      std::min(s.mpc.limits.cart_velocity_max_mps, -s.mpc.limits.cart_velocity_min_mps);
  c.jog.speed_loop = s.pid;
  c.jog.speed_loop.td_s = 0.0;
  c.jog.speed_loop.output_min = s.mpc.limits.force_min_n;
  c.jog.speed_loop.output_max = s.mpc.limits.force_max_n;
  c.speed_guard.velocity_min_mps = s.mpc.limits.cart_velocity_min_mps;
  c.speed_guard.velocity_max_mps = s.mpc.limits.cart_velocity_max_mps;
  c.speed_guard.force_min_n = s.mpc.limits.force_min_n;
  c.speed_guard.force_max_n = s.mpc.limits.force_max_n;
  if (can.hoist) c.hoist = hoist_axis_config(*can.hoist, s.pid.period_s);
  return c;
}

HoistAxisConfig hoist_axis_config(const config::HoistCanConfig& hoist, double period_s) {
  HoistAxisConfig h;
  h.drive.node = hoist.node.node_id;
  h.drive.drum = hoist.drum;
  h.drive.tpdo1_cob_id = hoist.tpdo1_cob_id;
  h.drive.tpdo2_cob_id = hoist.tpdo2_cob_id;
  h.drive.rpdo1_cob_id = hoist.rpdo1_cob_id;
  h.reference.rope_length_min_m = hoist.rope_length_min_m;
  h.reference.rope_length_max_m = hoist.rope_length_max_m;
  h.reference.speed_max_mps = hoist.speed_max_mps;
  h.reference.acceleration_max_mps2 = hoist.acceleration_max_mps2;
  h.reference.period_s = period_s;
  // As the travel drive's feedback: 20 periods unless safety.drive_feedback_stale_s says.
  h.watch.feedback_stale_after_ns = static_cast<std::uint64_t>(
      std::llround(RtCycleConfig::kDriveFeedbackStalePeriods * period_s * 1e9));
  return h;
}

SupervisorConfig make_supervisor_config(SupervisorConfig base,
                                        const config::ControllerConfig& controller) {
  const control::CraneParams& model = controller.scheme.mpc.model;
  base.pendulum_omega_rad_s = std::sqrt(model.gravity_mps2 / model.rope_length_m);
  return base;
}

void apply_safety(const config::SafetyConfig& safety, RtCycleConfig& cycle) {
  cycle.on_inclinometer_fault = safety.inclinometer_fault_stops
                                    ? InclinometerFaultReaction::kControlledStop
                                    : InclinometerFaultReaction::kZvOpenLoop;
  cycle.inclinometer_watch.frozen_after_s = safety.inclinometer_frozen_after_s;
  cycle.inclinometer_watch.frozen_velocity_change_mps =
      safety.inclinometer_frozen_velocity_change_mps;
  cycle.bus_watch.first_recovery_s = safety.bus_recovery_first_s;
  cycle.bus_watch.max_recovery_s = safety.bus_recovery_max_s;
  cycle.plan.max_shift_periods = safety.max_plan_age_periods;
  cycle.jog.at_rest_velocity_mps = safety.at_rest_velocity_mps;
  cycle.speed_guard.margin_mps = safety.overspeed_margin_mps;
  cycle.speed_guard.hold_s = safety.overspeed_hold_s;
  if (safety.drive_feedback_stale_s) {
    cycle.drive_feedback_stale_after_ns =
        static_cast<std::uint64_t>(std::llround(*safety.drive_feedback_stale_s * 1e9));
  }
  if (cycle.hoist) {
    // The hoist drive is enabled and watched by the travel drive's rules.
    if (cycle.drive_feedback_stale_after_ns) {
      cycle.hoist->watch.feedback_stale_after_ns = *cycle.drive_feedback_stale_after_ns;
    }
    cycle.hoist->enable.sequence_timeout_s = safety.enable_timeout_s;
    cycle.hoist->enable.step_timeout_s = safety.enable_step_timeout_s;
    cycle.hoist->enable.fault_reset_low_s = safety.fault_reset_low_s;
    cycle.hoist->enable.fault_reset_timeout_s = safety.fault_reset_timeout_s;
    cycle.hoist->enable.max_fault_resets = static_cast<unsigned>(safety.fault_reset_attempts);
    cycle.hoist->quick_stop_timeout_s = safety.fault_quick_stop_timeout_s;
  }
}

void apply_safety(const config::SafetyConfig& safety, SupervisorConfig& supervisor) {
  supervisor.stop_timeout_s = safety.stop_max_duration_s;
  supervisor.enable.sequence_timeout_s = safety.enable_timeout_s;
  supervisor.enable.step_timeout_s = safety.enable_step_timeout_s;
  supervisor.enable.fault_reset_low_s = safety.fault_reset_low_s;
  supervisor.enable.fault_reset_timeout_s = safety.fault_reset_timeout_s;
  supervisor.enable.max_fault_resets = static_cast<unsigned>(safety.fault_reset_attempts);
  supervisor.quick_stop_timeout_s = safety.quick_stop_timeout_s;
  supervisor.disable_timeout_s = safety.disable_timeout_s;
  supervisor.at_rest_sway_amplitude_rad = safety.at_rest_sway_deg * std::numbers::pi / 180.0;
  supervisor.at_rest_velocity_mps = safety.at_rest_velocity_mps;
  supervisor.fault_quick_stop_timeout_s = safety.fault_quick_stop_timeout_s;
}

std::unique_ptr<control::FallbackScheme> make_fallback(const config::ControllerConfig& controller,
                                                       const config::SafetyConfig& safety) {
  control::FallbackConfig fb;
  fb.acceleration_mps2 = safety.degraded_acceleration_mps2;
  return std::make_unique<control::FallbackScheme>(controller.scheme, fb);
}

EstimatorRetuning make_estimator_retuning(const control::SchemeConfig& scheme,
                                          const control::EstimatorConfig& estimator_config,
                                          const control::StateEstimator& estimator,
                                          bool measured_rope) {
  EstimatorRetuning r;
  const bool from_swing =
      scheme.kind == control::SchemeKind::kAntisway && scheme.antisway.adapt_rope_length;
  if (!measured_rope && !from_swing) return r;
  r.handover = std::make_unique<EstimatorHandover>(&estimator);
  r.retuner = std::make_unique<EstimatorRetuner>(estimator_config,
                                                 scheme.antisway.rope_update_share, *r.handover);
  return r;
}

}  // namespace antisway::core
