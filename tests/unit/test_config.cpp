// The controller configuration: paper values load, and bad files name file, line and key.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <string>

#include "daemon/config/controller_config.hpp"

namespace {

using antisway::config::ConfigError;
using antisway::config::ConfigIssue;
using antisway::config::ControllerConfig;
using antisway::config::IssueLog;
using antisway::config::Section;

std::string write_temp(const std::string& text) {
  char name[] = "/tmp/antisway_config_XXXXXX";
  const int fd = mkstemp(name);
  EXPECT_GE(fd, 0);
  close(fd);
  std::ofstream(name) << text;
  return name;
}

// Loads only the controller sections; top-level unknown keys are errors too.
std::vector<ConfigIssue> load(const std::string& text, ControllerConfig& out) {
  const std::string path = write_temp(text);
  IssueLog log(path);
  YAML::Node doc = antisway::config::parse_file(log);
  Section root(log, doc, "");
  if (log.empty()) {
    antisway::config::read_controller_config(root, out);
    root.finish();
  }
  std::remove(path.c_str());
  return log.issues();
}

TEST(ControllerConfig, PaperFileLoadsTheSectionVValues) {
  ControllerConfig c = antisway::config::paper_controller_config();
  IssueLog log(std::string(ANTISWAY_SOURCE_DIR) + "/config/paper.yaml");
  YAML::Node doc = antisway::config::parse_file(log);
  Section root(log, doc, "");
  antisway::config::read_controller_config(root, c);
  // The scenario sections belong to the scenario loader; consume them here.
  root.child("plant");
  root.child("scenario");
  root.child("sensors");
  root.finish();
  ASSERT_TRUE(log.empty()) << log.issues().front().to_string();
  EXPECT_DOUBLE_EQ(c.scheme.mpc.model.cart_mass_kg, 38.0);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.model.payload_mass_kg, 10.0);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.model.rope_length_m, 1.5);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.model.cart_viscous_friction_ns_per_m, 20.0);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.model.rope_damping_nms_per_rad, 0.1);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.limits.force_max_n, 1000.0);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.limits.cart_velocity_min_mps, -1.2);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.period_s, 0.024);
  EXPECT_EQ(c.scheme.mpc.prediction_horizon, 30);
  EXPECT_EQ(c.scheme.mpc.control_horizon, 5);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.weight_sway_rate, 5.0e-4);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.weight_force, 3.0e-6);
  EXPECT_DOUBLE_EQ(c.reference_speed_mps, 1.0);
  EXPECT_DOUBLE_EQ(c.scheme.pid.kp, 1800.0);
  EXPECT_DOUBLE_EQ(c.scheme.pid.ti_s, 0.2778);
  EXPECT_DOUBLE_EQ(c.scheme.pid.td_s, 0.0056);
  EXPECT_DOUBLE_EQ(c.scheme.pid.derivative_filter_n, 20.0);
  EXPECT_DOUBLE_EQ(c.scheme.pid.output_max, 1000.0);  // PID saturation follows the force limit
  EXPECT_DOUBLE_EQ(c.scheme.mpc.substep_period_s, 0.001);
  EXPECT_EQ(c.scheme.kind, antisway::control::SchemeKind::kMpcPid);
}

TEST(ControllerConfig, UnknownKeyIsNamedWithLine) {
  ControllerConfig c;
  const auto issues = load("model:\n  cart_mass_kg: 38\n  cart_mas_kg: 40\n", c);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].line, 3);
  EXPECT_EQ(issues[0].key, "model.cart_mas_kg");
  EXPECT_NE(issues[0].message.find("unknown key"), std::string::npos);
  EXPECT_NE(issues[0].to_string().find(":3:"), std::string::npos);
}

TEST(ControllerConfig, UnknownTopLevelSection) {
  ControllerConfig c;
  const auto issues = load("modle:\n  cart_mass_kg: 38\n", c);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "modle");
  EXPECT_EQ(issues[0].line, 1);
}

TEST(ControllerConfig, WrongTypeIsNamed) {
  ControllerConfig c;
  const auto issues = load("mpc:\n  prediction_horizon: thirty\n  control_horizon: 2.5\n", c);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].key, "mpc.prediction_horizon");
  EXPECT_EQ(issues[0].line, 2);
  EXPECT_NE(issues[0].message.find("integer"), std::string::npos);
  EXPECT_EQ(issues[1].key, "mpc.control_horizon");
  EXPECT_EQ(issues[1].line, 3);
}

TEST(ControllerConfig, ImpossibleValuesAreAllReportedAtOnce) {
  ControllerConfig c;
  const auto issues = load(
      "model:\n  cart_mass_kg: -5\n  rope_length_m: 0\n"
      "mpc:\n  prediction_horizon: 4\n  control_horizon: 5\n"
      "pid:\n  period_s: 0.007\n",
      c);
  // negative mass, zero rope, Nc > Np, 24 ms not a multiple of 7 ms
  ASSERT_EQ(issues.size(), 4u);
  EXPECT_EQ(issues[0].key, "model.cart_mass_kg");
  EXPECT_EQ(issues[0].line, 2);
  EXPECT_EQ(issues[1].key, "model.rope_length_m");
  EXPECT_EQ(issues[2].key, "mpc.control_horizon");
  EXPECT_NE(issues[2].message.find("exceeds the prediction horizon"), std::string::npos);
  EXPECT_EQ(issues[3].key, "mpc.period_s");
  EXPECT_NE(issues[3].message.find("multiple"), std::string::npos);
  // the original values stay in place where the new ones were rejected
  EXPECT_DOUBLE_EQ(c.scheme.mpc.model.cart_mass_kg, 38.0);
}

TEST(ControllerConfig, ACycleTooLongForTheVelocityLoopGainsIsRefused) {
  // Paper's gains and masses: kp T / M = 1800 x 0.030 / 48 = 1.125 >= 1 (the discrete pole of
  // the velocity loop's proportional part at 1 - 1.125 = -0.125: it overshoots every step).
  ControllerConfig c;
  const auto issues = load("pid:\n  period_s: 0.030\nmpc:\n  period_s: 0.030\n", c);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "pid.period_s");
  EXPECT_NE(issues[0].message.find("1.125"), std::string::npos) << issues[0].message;
  // 20 ms: 1800 x 0.020 / 48 = 0.75, accepted.
  ControllerConfig ok;
  EXPECT_TRUE(load("pid:\n  period_s: 0.020\nmpc:\n  period_s: 0.040\n", ok).empty());
}

TEST(ControllerConfig, UnknownSchemeAndSolver) {
  ControllerConfig c;
  const auto issues = load("controller:\n  scheme: lqr\nmpc:\n  solver: qpoases\n", c);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].key, "mpc.solver");
  EXPECT_EQ(issues[1].key, "controller.scheme");
  EXPECT_EQ(issues[1].line, 2);
}

TEST(ControllerConfig, ValuesAreRead) {
  ControllerConfig c;
  const auto issues = load(
      "mpc:\n  solver: ipopt\n  period_s: 0.048\n  control_horizon: 8\n"
      "controller:\n  scheme: zv-pid\n  velocity_reference: per-substep\n",
      c);
  ASSERT_TRUE(issues.empty()) << issues[0].to_string();
  EXPECT_EQ(c.scheme.mpc.solver, antisway::control::QpSolverKind::kIpopt);
  EXPECT_DOUBLE_EQ(c.scheme.mpc.period_s, 0.048);
  EXPECT_EQ(c.scheme.mpc.control_horizon, 8);
  EXPECT_EQ(c.scheme.kind, antisway::control::SchemeKind::kZvPid);
  EXPECT_EQ(c.scheme.velocity_reference, antisway::control::VelocityReference::kPerSubstep);
}

TEST(ControllerConfig, AntiswayIsAScheme) {
  ControllerConfig c;
  const auto issues = load("controller:\n  scheme: antisway\n", c);
  ASSERT_TRUE(issues.empty()) << issues[0].to_string();
  EXPECT_EQ(c.scheme.kind, antisway::control::SchemeKind::kAntisway);
}

TEST(ControllerConfig, AntiswaySettingsAreReadInTheirUnits) {
  ControllerConfig c;
  const auto issues = load(
      "antisway:\n  compensate_disturbance: false\n  disturbance_share_max: 0.3\n"
      "  stop_swing_weight: 2\n  theta_bias_max_deg: 3\n  adapt_rope_length: false\n"
      "  rope_update_share: 0.1\n  at_rest:\n    cart_speed_mps: 0.02\n    swing_m: 0.01\n"
      "    hold_after_s: 0.5\n",
      c);
  ASSERT_TRUE(issues.empty()) << issues[0].to_string();
  const antisway::control::AntiswayConfig& a = c.scheme.antisway;
  EXPECT_FALSE(a.compensate_disturbance);
  EXPECT_EQ(a.disturbance_share_max, 0.3);
  EXPECT_EQ(a.stop_swing_weight, 2.0);
  EXPECT_NEAR(a.theta_bias_max_rad, 3.0 * 3.14159265358979 / 180.0, 1e-12);  // 0.05236 rad
  EXPECT_FALSE(a.adapt_rope_length);
  EXPECT_EQ(a.rope_update_share, 0.1);
  EXPECT_EQ(a.at_rest.cart_speed_mps, 0.02);
  EXPECT_EQ(a.at_rest.swing_m, 0.01);
  EXPECT_EQ(a.at_rest.hold_after_s, 0.5);
  EXPECT_EQ(a.at_rest.release_swing_factor, 2.0);  // not given: the default
}

TEST(ControllerConfig, AntiswayWrongKeysAndValuesAreNamed) {
  ControllerConfig c;
  const auto issues = load(
      "antisway:\n  disturbance_share_max: 1.5\n  at_rest:\n    swing_mm: 5\n"
      "  rope_update_share: 0\n",
      c);
  std::set<std::string> keys;
  for (const ConfigIssue& i : issues) keys.insert(i.key);
  EXPECT_EQ(keys,
            (std::set<std::string>{"antisway.disturbance_share_max", "antisway.at_rest.swing_mm",
                                   "antisway.rope_update_share"}));
}

TEST(ControllerConfig, TuningIsManualUnlessAuto) {
  ControllerConfig c = antisway::config::paper_controller_config();
  ASSERT_TRUE(load("pid:\n  kp: 1234\n", c).empty());
  EXPECT_EQ(c.tuning, antisway::config::Tuning::kManual);
  EXPECT_DOUBLE_EQ(c.scheme.pid.kp, 1234.0);
  EXPECT_EQ(c.scheme.mpc.prediction_horizon, 30);
}

TEST(ControllerConfig, AutoTuningDerivesFromTheFilesModelLimitsAndSpeed) {
  // A workshop crane: 1300 kg, 3 m rope, +-2 kN, alpha 0.5 m/s; the values by hand from the rule
  // (control/auto_tuning.hpp): kp = 1300 * 37.5, N_P = ceil(3.4746 / 0.024) = 145, N_C = 29,
  // lambda_1 = 9 / 225, lambda_u = 1.5 (0.5 / 2000)^2, force noise 5 % and drift 3 / sqrt(s)
  // of 2 kN.
  ControllerConfig c = antisway::config::paper_controller_config();
  const auto issues = load(
      "model:\n  cart_mass_kg: 300\n  payload_mass_kg: 1000\n  rope_length_m: 3\n"
      "limits:\n  force_max_n: 2000\n  force_min_n: -2000\n  cart_velocity_max_mps: 0.6\n"
      "  cart_velocity_min_mps: -0.6\nreference:\n  speed_mps: 0.5\ncontroller:\n  tuning: auto\n",
      c);
  ASSERT_TRUE(issues.empty()) << issues[0].to_string();
  EXPECT_EQ(c.tuning, antisway::config::Tuning::kAuto);
  EXPECT_NEAR(c.scheme.pid.kp, 48750.0, 1e-8);
  EXPECT_NEAR(c.scheme.pid.ti_s, 10.0 / 37.5, 1e-12);
  EXPECT_EQ(c.scheme.pid.td_s, 0.0);
  EXPECT_EQ(c.scheme.mpc.prediction_horizon, 145);
  EXPECT_EQ(c.scheme.mpc.control_horizon, 29);
  EXPECT_NEAR(c.scheme.mpc.weight_sway_rate, 0.04, 1e-15);
  EXPECT_NEAR(c.scheme.mpc.weight_force, 9.375e-8, 1e-20);
  EXPECT_NEAR(c.estimator.force_noise_n, 100.0, 1e-12);
  EXPECT_NEAR(c.estimator.force_drift_n_per_sqrt_s, 6000.0, 1e-9);
  EXPECT_DOUBLE_EQ(c.scheme.pid.output_max, 2000.0);
}

TEST(ControllerConfig, SwayLimitIsReadFromLimitsAndOffByDefault) {
  ControllerConfig c = antisway::config::paper_controller_config();
  EXPECT_EQ(c.scheme.mpc.limits.sway_max_deg, 0.0);
  ASSERT_TRUE(load("limits:\n  sway_max_deg: 4.5\n", c).empty());
  EXPECT_DOUBLE_EQ(c.scheme.mpc.limits.sway_max_deg, 4.5);
  ControllerConfig bad = antisway::config::paper_controller_config();
  EXPECT_FALSE(load("limits:\n  sway_max_deg: -1\n", bad).empty());
}

TEST(ControllerConfig, AutoTuningRejectsTheKeysItSets) {
  ControllerConfig c;
  const auto issues = load(
      "controller:\n  tuning: auto\npid:\n  kp: 100\nmpc:\n  weight_force: 1.0e-6\n"
      "estimator:\n  force_noise_n: 10\n",
      c);
  ASSERT_EQ(issues.size(), 3u);
  EXPECT_EQ(issues[0].key, "pid.kp");
  EXPECT_EQ(issues[0].line, 4);
  EXPECT_NE(issues[0].message.find("tuning: auto"), std::string::npos);
  EXPECT_EQ(issues[1].key, "mpc.weight_force");
  EXPECT_EQ(issues[2].key, "estimator.force_noise_n");
}

TEST(ControllerConfig, UnknownTuningIsNamed) {
  ControllerConfig c;
  const auto issues = load("controller:\n  tuning: automatic\n", c);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "controller.tuning");
}

TEST(ControllerConfig, SyntaxErrorHasALine) {
  const std::string path = write_temp("model:\n  cart_mass_kg: [1, 2\n");
  IssueLog log(path);
  antisway::config::parse_file(log);
  std::remove(path.c_str());
  ASSERT_EQ(log.issues().size(), 1u);
  EXPECT_GT(log.issues()[0].line, 0);
  EXPECT_THROW(log.throw_if_any(), ConfigError);
}

TEST(ControllerConfig, MissingFileIsNamed) {
  IssueLog log("/nonexistent/antisway.yaml");
  antisway::config::parse_file(log);
  ASSERT_EQ(log.issues().size(), 1u);
  EXPECT_NE(log.issues()[0].to_string().find("/nonexistent/antisway.yaml"), std::string::npos);
}

}  // namespace
