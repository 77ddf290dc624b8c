#include "daemon/config/controller_config.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace antisway::config {

using control::CraneParams;
using control::Limits;

ControllerConfig paper_controller_config() {
  ControllerConfig c;  // the struct defaults are the paper's values
  c.scheme.pid.output_min = c.scheme.mpc.limits.force_min_n;
  c.scheme.pid.output_max = c.scheme.mpc.limits.force_max_n;
  c.estimator.model = c.scheme.mpc.model;
  return c;
}

namespace {

void read_crane(Section s, CraneParams& p) {
  s.number("cart_mass_kg", p.cart_mass_kg, Range::positive());
  s.number("payload_mass_kg", p.payload_mass_kg, Range::positive());
  s.number("rope_length_m", p.rope_length_m, Range::positive());
  s.number("cart_viscous_friction_ns_per_m", p.cart_viscous_friction_ns_per_m,
           Range::non_negative());
  s.number("rope_damping_nms_per_rad", p.rope_damping_nms_per_rad, Range::non_negative());
  s.number("gravity_mps2", p.gravity_mps2, Range::positive());
  s.finish();
}

void read_limits(Section s, Limits& l) {
  s.number("force_max_n", l.force_max_n, Range::positive());
  s.number("force_min_n", l.force_min_n, {-INFINITY, 0.0, false, true});
  s.number("cart_velocity_max_mps", l.cart_velocity_max_mps, Range::positive());
  s.number("cart_velocity_min_mps", l.cart_velocity_min_mps, {-INFINITY, 0.0, false, true});
  s.number("sway_max_deg", l.sway_max_deg, Range::closed(0.0, 45.0));
  s.finish();
}

void read_mpc(Section s, control::MpcConfig& m) {
  s.number("period_s", m.period_s, Range::positive());
  s.integer("prediction_horizon", m.prediction_horizon, Range::closed(1, 1000));
  s.integer("control_horizon", m.control_horizon, Range::closed(1, control::kMaxControlHorizon));
  s.number("weight_sway_rate", m.weight_sway_rate, Range::non_negative());
  s.number("weight_force", m.weight_force, Range::positive());
  s.number("weight_sway_angle", m.weight_sway_angle, Range::non_negative());
  int solver = m.solver == control::QpSolverKind::kIpopt ? 0 : 1;
  if (s.choice("solver", {"ipopt", "active-set"}, solver)) {
    m.solver = solver == 0 ? control::QpSolverKind::kIpopt : control::QpSolverKind::kActiveSet;
  }
  s.integer("max_iterations", m.max_iterations, Range::closed(1, 100000));
  if (m.control_horizon > m.prediction_horizon) {
    s.error("control_horizon",
            "control horizon N_C = " + std::to_string(m.control_horizon) +
                " exceeds the prediction horizon N_P = " + std::to_string(m.prediction_horizon));
  }
  s.finish();
}

void read_pid(Section s, control::PidConfig& p) {
  s.number("period_s", p.period_s, Range::positive());
  s.number("kp", p.kp, Range::non_negative());
  s.number("ti_s", p.ti_s, Range::positive());
  s.number("td_s", p.td_s, Range::non_negative());
  s.number("derivative_filter_n", p.derivative_filter_n, Range::positive());
  int on = p.derivative_on_measurement ? 1 : 0;
  if (s.choice("derivative_on", {"error", "measurement"}, on))
    p.derivative_on_measurement = on == 1;
  s.finish();
}

void read_estimator(Section s, control::EstimatorConfig& e) {
  s.number("cart_position_noise_m", e.cart_position_noise_m, Range::positive());
  s.number("cart_velocity_noise_mps", e.cart_velocity_noise_mps, Range::positive());
  s.number("theta_noise_rad", e.theta_noise_rad, Range::positive());
  s.integer("theta_delay_steps", e.theta_delay_steps, Range::closed(0, 1000));
  s.integer("max_theta_age_steps", e.max_theta_age_steps, Range::closed(0, 20));
  s.number("force_noise_n", e.force_noise_n, Range::positive());
  s.number("force_drift_n_per_sqrt_s", e.force_drift_n_per_sqrt_s, Range::non_negative());
  s.number("theta_accel_noise_rad_s2", e.theta_accel_noise_rad_s2, Range::positive());
  s.finish();
}

// With tuning: auto these keys are the rule's: giving one as well is an error, not a silent
// override.
void reject_tuned_keys(Section& root) {
  const struct {
    const char* section;
    std::vector<std::string> keys;
  } derived[] = {
      {"pid", {"kp", "ti_s", "td_s", "derivative_filter_n"}},
      {"mpc", {"prediction_horizon", "control_horizon", "weight_sway_rate", "weight_force"}},
      {"estimator", {"force_noise_n", "force_drift_n_per_sqrt_s"}},
  };
  for (const auto& d : derived) {
    Section s = root.child(d.section);
    for (const std::string& k : d.keys) {
      if (s.has(k)) s.error(k, "set by controller.tuning: auto (remove it, or use tuning: manual)");
    }
  }
}

// The antisway scheme's own settings (control/antisway_config.hpp; the other schemes ignore
// them). Its velocity-loop gains come from controller.tuning: auto only.
void read_antisway(Section s, control::AntiswayConfig& a) {
  s.boolean("compensate_disturbance", a.compensate_disturbance);
  s.number("disturbance_share_max", a.disturbance_share_max, Range::closed(0.0, 1.0));
  s.number("disturbance_filter_s", a.disturbance_filter_s, Range::non_negative());
  s.number("stop_swing_weight", a.stop_swing_weight, Range::non_negative());
  s.number("stop_terminal_share", a.stop_terminal_share, Range{0.0, 1.0, true, false});
  s.number("stop_terminal_weight", a.stop_terminal_weight, Range::non_negative());
  s.boolean("timed_stop", a.timed_stop);
  s.number("stop_force_share", a.stop_force_share, Range{0.0, 1.0, true, false});
  s.number("stop_time_periods", a.stop_time_periods, Range::non_negative());
  s.number("timed_stop_weight", a.timed_stop_weight, Range::non_negative());
  s.boolean("estimate_theta_bias", a.estimate_theta_bias);
  double bias_max_deg = a.theta_bias_max_rad * 180.0 / std::numbers::pi;
  if (s.number("theta_bias_max_deg", bias_max_deg, Range::closed(0.0, 45.0))) {
    a.theta_bias_max_rad = bias_max_deg * std::numbers::pi / 180.0;
  }
  s.boolean("adapt_rope_length", a.adapt_rope_length);
  s.number("rope_update_share", a.rope_update_share, Range{0.0, 1.0, true, false});
  {
    Section r = s.child("at_rest");
    r.number("cart_speed_mps", a.at_rest.cart_speed_mps, Range::positive());
    r.number("swing_m", a.at_rest.swing_m, Range::positive());
    r.number("hold_after_s", a.at_rest.hold_after_s, Range::non_negative());
    r.number("release_swing_factor", a.at_rest.release_swing_factor,
             Range{1.0, std::numeric_limits<double>::infinity(), false, false});
    r.finish();
  }
  s.finish();
}

}  // namespace

void apply_auto_tuning(ControllerConfig& c) {
  control::MpcConfig& mpc = c.scheme.mpc;
  const control::AutoTuning t = control::auto_tune(
      control::AutoTuningInput{mpc.model, mpc.limits, c.reference_speed_mps, c.scheme.pid.period_s,
                               mpc.period_s, c.scheme.longest_rope_m});
  c.scheme.pid.kp = t.kp;
  c.scheme.pid.ti_s = t.ti_s;
  c.scheme.pid.td_s = t.td_s;
  c.scheme.pid.derivative_filter_n = t.derivative_filter_n;
  c.scheme.antisway.pid_kp = t.antisway_kp;
  c.scheme.antisway.pid_ti_s = t.antisway_ti_s;
  mpc.prediction_horizon = t.prediction_horizon;
  mpc.control_horizon = t.control_horizon;
  mpc.weight_sway_rate = t.weight_sway_rate;
  mpc.weight_force = t.weight_force;
  c.estimator.force_noise_n = t.force_noise_n;
  c.estimator.force_drift_n_per_sqrt_s = t.force_drift_n_per_sqrt_s;
}

void use_hoist_rope(ControllerConfig& c, double longest_rope_m) {
  c.scheme.longest_rope_m = longest_rope_m;
  if (c.tuning == Tuning::kAuto) apply_auto_tuning(c);
}

void read_controller_config(Section& root, ControllerConfig& out) {
  control::MpcConfig& mpc = out.scheme.mpc;
  read_crane(root.child("model"), mpc.model);
  read_limits(root.child("limits"), mpc.limits);
  read_mpc(root.child("mpc"), mpc);
  read_pid(root.child("pid"), out.scheme.pid);
  {
    Section ref = root.child("reference");
    ref.number("speed_mps", out.reference_speed_mps, Range::positive());
    if (out.reference_speed_mps > mpc.limits.cart_velocity_max_mps) {
      ref.error("speed_mps", "the operator speed exceeds limits.cart_velocity_max_mps");
    }
    ref.finish();
  }
  {
    Section ctl = root.child("controller");
    std::string name;
    if (ctl.text("scheme", name) && !control::scheme_from_string(name, out.scheme.kind)) {
      ctl.error("scheme", "'" + name + "' is not one of: mpc, mpc-pid, zv-pid, pid, antisway");
    }
    int vref = out.scheme.velocity_reference == control::VelocityReference::kPerPeriod ? 0 : 1;
    if (ctl.choice("velocity_reference", {"per-period", "per-substep"}, vref)) {
      out.scheme.velocity_reference = vref == 0 ? control::VelocityReference::kPerPeriod
                                                : control::VelocityReference::kPerSubstep;
    }
    ctl.number("friction_feedforward_n", out.scheme.friction_feedforward_n, Range::non_negative());
    ctl.number("friction_feedforward_band_mps", out.scheme.friction_feedforward_band_mps,
               Range::positive());
    int tuning = out.tuning == Tuning::kAuto ? 1 : 0;
    if (ctl.choice("tuning", {"manual", "auto"}, tuning))
      out.tuning = tuning == 1 ? Tuning::kAuto : Tuning::kManual;
    ctl.finish();
  }
  read_estimator(root.child("estimator"), out.estimator);
  read_antisway(root.child("antisway"), out.scheme.antisway);

  if (out.tuning == Tuning::kAuto) {
    reject_tuned_keys(root);
    if (root.log().empty()) apply_auto_tuning(out);
  }

  // Derived and cross-checked values.
  out.scheme.pid.output_min = mpc.limits.force_min_n;
  out.scheme.pid.output_max = mpc.limits.force_max_n;
  mpc.substep_period_s = out.scheme.pid.period_s;
  out.estimator.model = mpc.model;
  out.estimator.period_s = out.scheme.pid.period_s;
  const double ratio = mpc.period_s / out.scheme.pid.period_s;
  Section mpc_section = root.child("mpc");
  if (std::abs(ratio - std::round(ratio)) > 1e-6 || ratio < 0.5) {
    mpc_section.error("period_s", "the MPC period " + std::to_string(mpc.period_s) +
                                      " s is not a whole multiple of pid.period_s = " +
                                      std::to_string(out.scheme.pid.period_s) + " s");
  } else if (std::round(ratio) > control::kMaxPlanSubsteps) {
    mpc_section.error("period_s", "the MPC period holds more than " +
                                      std::to_string(control::kMaxPlanSubsteps) + " PID periods");
  }
  // The velocity loop at its period: on the model's mass M the proportional part alone moves the
  // discrete pole to 1 - kp T / M. At kp T / M >= 1 the loop overshoots every step, at 2 it is
  // unstable: a cycle too long for these gains cannot work.
  const double total_mass_kg = mpc.model.cart_mass_kg + mpc.model.payload_mass_kg;
  const double pole_shift = out.scheme.pid.kp * out.scheme.pid.period_s / total_mass_kg;
  if (total_mass_kg > 0.0 && pole_shift >= 1.0) {
    root.child("pid").error(
        "period_s", "pid.kp x pid.period_s / (model masses) = " + std::to_string(pole_shift) +
                        " >= 1: at this period the velocity loop's discrete pole 1 - kp T / M = " +
                        std::to_string(1.0 - pole_shift) +
                        " is not in (0, 1) and the loop oscillates; shorten pid.period_s (and "
                        "can.sync_period_s) or lower pid.kp");
  }
}

}  // namespace antisway::config
