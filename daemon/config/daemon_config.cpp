#include "daemon/config/daemon_config.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <sstream>

#include "control/crane_model.hpp"
#include "control/hoisting_mpc.hpp"
#include "control/mpc.hpp"
#include "control/pendulum_mode.hpp"
#include "daemon/config/can_bus_load.hpp"
#include "daemon/config/lab_crane_defaults.hpp"

namespace antisway::config {

namespace {

std::string format_seconds(double s) {
  std::ostringstream o;
  o << s << " s";
  return o.str();
}

void read_rt(Section s, RtConfig& r) {
  s.integer("loop_priority", r.loop_priority, Range::closed(1, 99));
  s.integer("mpc_priority", r.mpc_priority, Range::closed(1, 99));
  s.integer("loop_cpu", r.loop_cpu, Range::closed(-1, 1023));
  s.integer("mpc_cpu", r.mpc_cpu, Range::closed(-1, 1023));
  s.boolean("lock_memory", r.lock_memory);
  s.integer("overrun_fault_count", r.overrun_fault_count, Range::closed(1, 100000));
  s.number("overrun_window_s", r.overrun_window_s, Range::positive());
  s.boolean("catch_up_late_ticks", r.catch_up_late_ticks);
  if (r.mpc_priority >= r.loop_priority) {
    s.error("mpc_priority",
            "the MPC thread must run below the loop's priority " + std::to_string(r.loop_priority));
  }
  s.finish();
}

// The timeouts of the drive's CiA 402 sequences (core::SupervisorConfig, EnableSequencer).
void read_drive_sequences(Section& s, SafetyConfig& c) {
  const Range timeout = Range::closed(0.001, 600.0);
  s.number("enable_timeout_s", c.enable_timeout_s, timeout);
  s.number("enable_step_timeout_s", c.enable_step_timeout_s, timeout);
  s.number("fault_reset_low_s", c.fault_reset_low_s, Range::closed(0.001, 1.0));
  s.number("fault_reset_timeout_s", c.fault_reset_timeout_s, timeout);
  s.integer("fault_reset_attempts", c.fault_reset_attempts, Range::closed(1, 10));
  s.number("quick_stop_timeout_s", c.quick_stop_timeout_s, timeout);
  s.number("disable_timeout_s", c.disable_timeout_s, timeout);
  // The whole sequence bounds its parts: shorter, it would cut a step or a reset short.
  if (c.enable_timeout_s < c.enable_step_timeout_s) {
    s.error("enable_timeout_s", "must be at least enable_step_timeout_s (" +
                                    format_seconds(c.enable_step_timeout_s) +
                                    "): the whole enable sequence includes each of its steps");
  }
  const double resets_s = c.fault_reset_attempts * (c.fault_reset_low_s + c.fault_reset_timeout_s);
  if (c.enable_timeout_s < resets_s) {
    s.error("enable_timeout_s",
            "must be at least fault_reset_attempts x (fault_reset_low_s + fault_reset_timeout_s) "
            "(" +
                format_seconds(resets_s) +
                "): the whole enable sequence includes its fault resets");
  }
}

void read_safety(Section s, SafetyConfig& c) {
  s.integer("max_plan_age_periods", c.max_plan_age_periods, Range::closed(1, 100));
  s.number("ipopt_deadline_s", c.ipopt_deadline_s, Range::positive());
  s.number("stop_max_duration_s", c.stop_max_duration_s, Range::positive());
  read_drive_sequences(s, c);
  s.number("at_rest_sway_deg", c.at_rest_sway_deg, Range::closed(0.01, 30.0));
  s.number("at_rest_velocity_mps", c.at_rest_velocity_mps, Range::positive());
  const std::vector<std::string> reactions{"zv_open_loop", "controlled_stop"};
  int reaction = c.inclinometer_fault_stops ? 1 : 0;
  if (s.choice("on_inclinometer_fault", reactions, reaction)) {
    c.inclinometer_fault_stops = reaction == 1;
  }
  s.number("degraded_acceleration_mps2", c.degraded_acceleration_mps2, Range::closed(0.01, 20.0));
  s.number("inclinometer_frozen_after_s", c.inclinometer_frozen_after_s, Range::closed(0.01, 10.0));
  s.number("inclinometer_frozen_velocity_change_mps", c.inclinometer_frozen_velocity_change_mps,
           Range::closed(0.001, 10.0));
  s.number("fault_quick_stop_timeout_s", c.fault_quick_stop_timeout_s, Range::positive());
  s.number("bus_recovery_first_s", c.bus_recovery_first_s, Range::closed(0.001, 60.0));
  s.number("bus_recovery_max_s", c.bus_recovery_max_s, Range::closed(0.001, 600.0));
  s.number("overspeed_margin_mps", c.overspeed_margin_mps, Range::closed(0.0, 5.0));
  s.number("overspeed_hold_s", c.overspeed_hold_s, Range::closed(0.0, 1.0));
  if (s.has("drive_feedback_stale_s")) {
    double stale_s = 0.0;
    s.number("drive_feedback_stale_s", stale_s, Range::closed(0.0, 10.0));
    c.drive_feedback_stale_s = stale_s;
  }
  if (c.bus_recovery_max_s < c.bus_recovery_first_s) {
    s.error("bus_recovery_max_s", "must be at least bus_recovery_first_s");
  }
  s.finish();
}

void read_logging(Section s, LoggingConfig& c) {
  int level = 2;
  const std::vector<std::string> levels{"trace", "debug", "info", "warn", "error"};
  if (s.choice("level", levels, level)) c.level = levels[static_cast<std::size_t>(level)];
  s.finish();
}

void read_trace(Section s, TraceConfig& c) {
  s.number("ring_seconds", c.ring_seconds, Range::closed(1.0, 3600.0));
  s.finish();
}

void read_control(Section s, ControlSocketConfig& c) {
  s.text("socket", c.path);
  s.text("group", c.group);
  if (c.path.empty() || c.path.front() != '/')
    s.error("socket", "the control socket needs an absolute path");
  s.finish();
}

}  // namespace

void read_daemon_sections(Section& root, DaemonConfig& c) {
  read_can_config(root, c.can);
  read_rt(root.child("rt"), c.rt);
  read_safety(root.child("safety"), c.safety);
  read_logging(root.child("logging"), c.logging);
  read_trace(root.child("trace"), c.trace);
  read_control(root.child("control"), c.control);
}

DaemonConfig load_daemon_config(const std::string& path) {
  DaemonConfig c;
  c.controller = paper_controller_config();
  // The product's own scheme unless controller.scheme says otherwise; the paper's MPC-PID is
  // `scheme: mpc-pid` (crane-scenario's files keep the paper's default).
  c.controller.scheme.kind = control::SchemeKind::kAntisway;
  IssueLog log(path);
  YAML::Node doc = parse_file(log);
  log.throw_if_any();
  Section root(log, doc, "");
  read_controller_config(root, c.controller);
  read_daemon_sections(root, c);
  root.finish();
  const control::Limits& limits = c.controller.scheme.mpc.limits;
  derive_drive_speed_limits(c.can.drive, std::max(std::abs(limits.cart_velocity_max_mps),
                                                  std::abs(limits.cart_velocity_min_mps)));

  // Across sections.
  if (c.can.hoist && root.log().empty()) {
    use_hoist_rope(c.controller, c.can.hoist->rope_length_max_m);
  }
  if (std::abs(c.can.sync_period_s - c.controller.scheme.pid.period_s) > 1e-9) {
    Section can = root.child("can");
    can.error("sync_period_s", "the SYNC period must equal pid.period_s (" +
                                   std::to_string(c.controller.scheme.pid.period_s) +
                                   " s): one SYNC per control cycle");
  }
  if (c.safety.drive_feedback_stale_s && *c.safety.drive_feedback_stale_s != 0.0 &&
      *c.safety.drive_feedback_stale_s <= 2.0 * c.can.sync_period_s) {
    Section safety = root.child("safety");
    safety.error(
        "drive_feedback_stale_s",
        "must exceed two SYNC periods (can.sync_period_s = " + std::to_string(c.can.sync_period_s) +
            " s): one late TPDO would stop the crane (or be 0: the heartbeat alone)");
  }
  if (c.controller.scheme.kind == control::SchemeKind::kMpc &&
      c.can.drive.mode != drivers::cia402::Mode::kCyclicSynchronousTorque) {
    Section drive = root.child("drive");
    drive.error("mode", "controller.scheme mpc sends a force: it needs drive.mode torque");
  }
  log.throw_if_any();
  return c;
}

std::string describe_daemon_config(const DaemonConfig& c) {
  std::ostringstream s;
  const control::MpcConfig& mpc = c.controller.scheme.mpc;
  const control::PendulumMode mode = control::pendulum_mode(mpc.model);
  s << "scheme: " << control::to_string(c.controller.scheme.kind) << "\n";
  s << "pendulum: period " << 2.0 * std::numbers::pi / mode.natural_frequency_rad_s << " s (wn "
    << mode.natural_frequency_rad_s << " rad/s, damping ratio " << mode.damping_ratio << ")\n";
  for (double period : {c.controller.scheme.pid.period_s, mpc.period_s}) {
    const auto d = control::discretize_zoh(control::continuous_model(mpc.model), period);
    const Eigen::Vector4cd poles = d.Ad.eigenvalues();
    s << "discrete model poles at " << period * 1e3 << " ms:";
    for (int i = 0; i < 4; ++i) {
      s << " " << poles[i].real() << (poles[i].imag() >= 0 ? "+" : "") << poles[i].imag() << "i"
        << " (|" << std::abs(poles[i]) << "|)";
    }
    s << "\n";
  }
  const BusLoadEstimate load = estimate_bus_load(c.can, c.can.sync_period_s);
  s << "bus load: " << 100.0 * load.load << " % of " << c.can.bitrate_bps / 1e3 << " kbit/s\n";
  for (const BusLoadFrame& f : load.frames) {
    s << "  " << f.name << " 0x" << std::hex << std::uppercase << f.cob_id << std::dec
      << std::nouppercase << ": " << f.data_bytes << " bytes, " << f.frames_per_s << "/s, "
      << f.bits << " bits worst case\n";
  }
  if (c.can.hoist) {
    const HoistCanConfig& h = *c.can.hoist;
    const drivers::HoistDrum drum(h.drum);
    s << "hoist: node " << unsigned{h.node.node_id} << ", " << drum.increments_per_metre()
      << " increments per metre of hook travel, rope " << h.drum.rope_length_at_reference_m
      << " m at " << h.drum.reference_position_increments << " increments, soft limits "
      << h.rope_length_min_m << ".." << h.rope_length_max_m << " m\n";
    s << "hoist: the travel controller plans, filters and shapes on the rope the hoist "
         "measures (model.rope_length_m until its first plausible length)\n";
    const control::SchemeKind kind = c.controller.scheme.kind;
    if (kind == control::SchemeKind::kMpc || kind == control::SchemeKind::kMpcPid) {
      s << "warning: hoist with controller.scheme " << control::to_string(kind)
        << ": the paper's scheme plans on model.rope_length_m whatever the hoist measures (only "
           "its filter follows the rope), so its stop on another rope leaves a swing; antisway "
           "plans on the measured rope\n";
    }
  }
  // MPC budget: time a few solves from representative states against the period; with a hoist
  // and antisway, rebuild and solve (HoistingMpc) with the rope moving over its whole range.
  const bool rebuilds = c.can.hoist && c.controller.scheme.kind == control::SchemeKind::kAntisway &&
                        mpc.solver == control::QpSolverKind::kActiveSet;
  std::unique_ptr<control::Mpc> fixed;
  std::unique_ptr<control::HoistingMpc> hoisting;
  if (rebuilds) {
    hoisting = std::make_unique<control::HoistingMpc>(mpc, control::SwayWeights::kScaledWithRope);
  } else {
    fixed = std::make_unique<control::Mpc>(mpc);
  }
  control::MpcPlan plan;
  double worst_us = 0.0;
  constexpr int kSolves = 200;
  for (int i = 0; i < kSolves; ++i) {
    const double v = 1.2 * std::sin(0.1 * i);
    const control::State x(0.0, v, 0.1 * std::cos(0.13 * i), 0.2 * std::sin(0.07 * i));
    const double w = i % 50 < 25 ? c.controller.reference_speed_mps : 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    if (hoisting) {
      const HoistCanConfig& h = *c.can.hoist;
      const double share = static_cast<double>(i) / (kSolves - 1);
      const double l = h.rope_length_min_m + share * (h.rope_length_max_m - h.rope_length_min_m);
      hoisting->step(x, w, control::RopeMotion{l, 0.5, 0.0}, plan);
    } else {
      fixed->step(x, w, plan);
    }
    const auto t1 = std::chrono::steady_clock::now();
    worst_us = std::max(worst_us, std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  s << "MPC budget: " << mpc.period_s * 1e3 << " ms period, N_P " << mpc.prediction_horizon
    << ", N_C " << mpc.control_horizon << ", solver "
    << (mpc.solver == control::QpSolverKind::kIpopt ? "ipopt" : "active-set") << ": slowest of "
    << kSolves << (rebuilds ? " rebuilds for a new rope plus solves " : " solves ") << worst_us
    << " us (" << 100.0 * worst_us * 1e-6 / mpc.period_s << " % of the period)\n";
  // An identity of zeros is the templates' placeholder: commissioning a real device against it
  // stops at the first node with "identity mismatch". Say so before the first start.
  const auto placeholder = [&](const char* name, const CanNodeConfig& node) {
    if (node.identity && node.identity->vendor_id == 0 && node.identity->product_code == 0) {
      s << "warning: " << name << ".identity is the template's placeholder (vendor_id and "
        << "product_code 0x00000000): enter the device's 0x1018 values (its datasheet, or an SDO "
        << "upload of 0x1018:01 and :02), or remove the key not to check it\n";
    }
  };
  const std::string lab = lab_crane_warning(mpc.model, mpc.limits);
  if (!lab.empty()) s << "warning: " << lab << "\n";
  for (const std::string& w : can_config_warnings(c.can)) s << "warning: " << w << "\n";
  placeholder("drive", c.can.drive.node);
  placeholder("inclinometer", c.can.inclinometer.node);
  if (c.can.buttons.source == ButtonSource::kCan) placeholder("buttons.can", c.can.buttons.node);
  if (c.can.hoist) placeholder("hoist", c.can.hoist->node);
  return s.str();
}

}  // namespace antisway::config
