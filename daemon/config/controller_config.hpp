#pragma once

#include <string>

#include "common/config/yaml_section.hpp"
#include "control/auto_tuning.hpp"
#include "control/controller_scheme.hpp"
#include "control/state_estimator.hpp"

namespace antisway::config {

// How the gains, horizons, weights and the estimator's force noises are chosen.
enum class Tuning {
  kManual,  // as the file gives them (absent keys: the paper's values)
  kAuto,    // derived from the model, the limits and alpha by control::auto_tune
};

// Everything the controller needs: the model, limits, MPC, PID, operator reference, scheme,
// estimator.
struct ControllerConfig {
  control::SchemeConfig scheme;      // holds mpc (with model and limits) and pid
  double reference_speed_mps = 1.0;  // alpha of equation (6)
  control::EstimatorConfig estimator;
  Tuning tuning = Tuning::kManual;  // controller.tuning
};

// controller.tuning: auto: overwrites the PID gains, the MPC horizons and weights and the
// estimator's force noises with control::auto_tune of c's model, limits, alpha and periods.
void apply_auto_tuning(ControllerConfig& c);

// With a hoist: its longest rope into the scheme (SchemeConfig::longest_rope_m) and, with
// tuning: auto, the tuning again, now with the horizon for that rope (AutoTuningInput).
void use_hoist_rope(ControllerConfig& c, double longest_rope_m);

// The paper's section V values (Table I, (10)-(11), weights, horizons, PID gains).
ControllerConfig paper_controller_config();

// Reads the sections model, limits, mpc, pid, reference, controller, estimator of `root` into `out`
// (absent keys keep out's values) and checks the values against each other. Issues go to root's
// log.
void read_controller_config(Section& root, ControllerConfig& out);

}  // namespace antisway::config
