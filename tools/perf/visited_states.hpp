#pragma once
// The MPC inputs a scenario run really produces: the state and reference handed to every
// scheme.plan() call. tools/scenario/run_scenario() keeps only the true plant state in its trace,
// not what the controller saw (the Kalman estimate when the estimator is on), so this is the same
// loop as run_scenario (scheme, nonlinear plant, sensors, estimator, in the same order), with the
// plan inputs recorded. If run_scenario's loop changes, change this one with it.

#include <cmath>
#include <vector>

#include "control/controller_scheme.hpp"
#include "control/operator_reference.hpp"
#include "control/state_estimator.hpp"
#include "tools/scenario/scenario_config.hpp"
#include "tools/sim/nonlinear_crane.hpp"
#include "tools/sim/sensors.hpp"

namespace antisway::perf {

struct MpcInput {
  control::State x;
  double reference_mps = 0.0;
};

inline std::vector<MpcInput> visited_mpc_inputs(const scenario::ScenarioFile& f,
                                                control::SchemeKind kind, bool use_estimator) {
  control::SchemeConfig scheme_config = f.controller.scheme;
  scheme_config.kind = kind;
  auto scheme = control::make_scheme(scheme_config);
  const double dt = scheme_config.pid.period_s;
  const long steps = std::lround(f.scenario.duration_s / dt);
  const long per_plan = std::lround(scheme_config.mpc.period_s / dt);

  auto to_state = [](const sim::PlantState& p) {
    return control::State(p.cart_pos_m, p.cart_vel_mps, p.theta_rad, p.theta_dot_rad_s);
  };
  sim::NonlinearCrane plant(f.scenario.plant);
  plant.reset(sim::PlantState{});
  sim::CraneSensors sensors(f.scenario.sensors);
  control::StateEstimator estimator(f.controller.estimator);
  estimator.reset(to_state(plant.state()));
  scheme->reset(to_state(plant.state()));

  std::vector<MpcInput> inputs;
  control::MpcPlan plan;
  int substep = 0;
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double w =
        control::operator_reference(f.scenario.forward_pressed(t), f.scenario.backward_pressed(t),
                                    f.controller.reference_speed_mps);
    const control::State x = use_estimator ? estimator.state() : to_state(plant.state());
    if (scheme->uses_mpc() && k % per_plan == 0) {
      inputs.push_back({x, w});
      scheme->plan(x, w, plan);
      substep = 0;
    }
    const control::TickOutput out = scheme->tick(x, w, plan, substep++);
    plant.step(out.force_n, f.scenario.disturbance_n(t), dt);
    if (use_estimator) {
      const sim::SensorReadings m = sensors.sample(plant.state());
      estimator.predict(out.force_n);
      estimator.correct(m.cart_pos_m, m.cart_vel_mps, m.theta_rad, true);
    }
  }
  return inputs;
}

}  // namespace antisway::perf
