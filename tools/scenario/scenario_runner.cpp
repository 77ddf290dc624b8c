#include "tools/scenario/scenario_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "control/crane_model.hpp"
#include "control/operator_reference.hpp"
#include "control/plan_shift.hpp"
#include "control/rope_length_estimator.hpp"
#include "control/state_estimator.hpp"
#include "daemon/core/daemon_assembly.hpp"
#include "tools/scenario/scenario_plant.hpp"
#include "tools/sim/sensors.hpp"

namespace antisway::scenario {

namespace {

control::State to_state(const sim::PlantState& p) {
  return control::State(p.cart_pos_m, p.cart_vel_mps, p.theta_rad, p.theta_dot_rad_s);
}

}  // namespace

RunResult run_scenario(const ScenarioFile& f, const RunOptions& options) {
  control::SchemeConfig scheme_config = f.controller.scheme;
  scheme_config.kind = options.scheme;
  auto scheme = control::make_scheme(scheme_config);

  const double dt = scheme_config.pid.period_s;
  const long steps = std::lround(f.scenario.duration_s / dt);
  const long per_plan = std::lround(scheme_config.mpc.period_s / dt);

  ScenarioPlant plant(f.scenario, dt);
  // With a hoist the controller gets the rope the hoist measures (the daemon's HoistAxis), the
  // estimator's filter follows it, and the swing's estimate is not used.
  const bool measured_rope = plant.hoisting();
  const bool follow_rope = measured_rope && options.follow_rope;
  sim::CraneSensors sensors(f.scenario.sensors);
  control::StateEstimator estimator(f.controller.estimator);
  estimator.reset(to_state(plant.state()));
  // As antiswayd, with the daemon's own objects: with antisway planning on the rope found from
  // the swing, a Kalman filter for it is built after the plan and taken over with the estimate
  // on the next estimator update.
  control::StateEstimator* filter = &estimator;
  core::EstimatorRetuning retuning;
  if (options.use_estimator) {
    retuning = core::make_estimator_retuning(scheme_config, f.controller.estimator, estimator,
                                             measured_rope);
  }
  control::RopeLengthEstimatorConfig rope_config;
  rope_config.period_s = dt;
  rope_config.gravity_mps2 = scheme_config.mpc.model.gravity_mps2;
  rope_config.nominal_length_m = scheme_config.mpc.model.rope_length_m;
  rope_config.theta_delay_samples = f.controller.estimator.theta_delay_steps;
  control::RopeLengthEstimator rope(rope_config);

  RunResult r;
  r.trace.reserve(static_cast<std::size_t>(steps));
  if (measured_rope) r.hoist.reserve(static_cast<std::size_t>(steps));
  control::MpcPlan plan, pending;
  const control::DiscreteModel substep_model = control::discretize_zoh(
      control::continuous_model(scheme_config.mpc.model), scheme_config.pid.period_s);
  int substep = 0;
  if (options.plan_handover_ticks < 0 || options.plan_handover_ticks >= per_plan) {
    throw std::invalid_argument("RunOptions.plan_handover_ticks must be in [0, MPC period)");
  }
  scheme->reset(to_state(plant.state()));
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double w =
        control::operator_reference(f.scenario.forward_pressed(t), f.scenario.backward_pressed(t),
                                    f.controller.reference_speed_mps);
    const control::State truth = to_state(plant.state());
    const control::State x = options.use_estimator ? filter->state() : truth;
    // The estimator's unmodelled force (none without the estimator): only antisway uses it.
    const double d_hat = options.use_estimator ? filter->force_disturbance_n() : 0.0;
    const double rope_m = measured_rope ? plant.rope_length_m() : rope.length_m();
    if (scheme->uses_mpc() && k % per_plan == 0) {
      scheme->observe_disturbance_for_plan(d_hat);
      if (follow_rope || (!measured_rope && options.use_estimator)) {
        scheme->observe_rope_length_for_plan(rope_m);
        if (follow_rope) scheme->observe_rope_speed_for_plan(plant.rope_speed_mps());
      }
      if (options.on_plan) options.on_plan(x, w);
      const auto t0 = std::chrono::steady_clock::now();
      control::MpcPlan& target = options.plan_handover_ticks > 0 ? pending : plan;
      const control::SolveStatus status = scheme->plan(x, w, target);
      const auto t1 = std::chrono::steady_clock::now();
      r.solve_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      // What the daemon's MPC thread does after the hand-over (MpcStage::after_plan).
      scheme->after_plan();
      if (retuning.retuner) retuning.retuner->update(rope_m);
      r.solve_iterations.push_back(target.iterations);
      if (status != control::SolveStatus::kOptimal) ++r.solve_failures;
      if (options.plan_handover_ticks == 0) substep = 0;
    }
    if (options.plan_handover_ticks > 0 && scheme->uses_mpc()) {
      if (k % per_plan == options.plan_handover_ticks) {
        plan = pending;
        substep = options.plan_handover_ticks;
      } else if (k % per_plan == 0 && k > 0) {
        // Until then the previous plan shifted by a period, as the daemon's plan selector builds
        // it: its second force, the sub-step velocities predicted again from the state now.
        plan = control::shifted_plan(plan, 1, 0, x, substep_model);
        substep = 0;
      }
    }
    scheme->observe_disturbance_for_tick(d_hat);
    if (follow_rope) scheme->observe_rope_length_for_tick(rope_m);
    const control::TickOutput out = scheme->tick(x, w, plan, substep++);
    const double d = f.scenario.disturbance_n(t);
    r.trace.push_back(ctl::TraceRow{t, w, plant.payload_velocity_mps(), truth[0], truth[1],
                                    truth[2], truth[3], out.force_n, out.force_ff_n, d});
    if (measured_rope) {
      r.hoist.push_back(
          HoistRow{plant.rope_length_m(), plant.rope_speed_mps(), plant.hoist_reference_mps()});
    }
    plant.step(t, out.force_n, d, dt);
    if (options.use_estimator) {
      const sim::SensorReadings m = sensors.sample(plant.state());
      if (retuning.handover) {
        double rope_m = 0.0;
        if (control::StateEstimator* fresh = retuning.handover->take(filter, rope_m))
          filter = fresh;
      }
      filter->predict(out.force_n);
      filter->correct(m.cart_pos_m, m.cart_vel_mps, m.theta_rad, true);
      rope.update(m.cart_vel_mps, m.theta_rad);
    }
  }
  if (rope.has_estimate()) r.rope_length_estimate_m = rope.length_m();
  r.metrics = compute_metrics(
      r.trace, metric_windows(f.scenario, f.controller.reference_speed_mps, f.scenario.duration_s),
      r.solve_us);
  return r;
}

}  // namespace antisway::scenario
