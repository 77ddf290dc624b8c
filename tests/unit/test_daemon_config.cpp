// The daemon's single configuration file: the templates load, and the checks across sections name
// the key that is wrong.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/app/daemon_run.hpp"
#include "daemon/config/daemon_config.hpp"
#include "daemon/core/daemon_assembly.hpp"
#include "daemon/core/supervisor.hpp"

namespace {

using antisway::config::ConfigError;
using antisway::config::DaemonConfig;
using antisway::config::load_daemon_config;

std::string source(const char* rel) { return std::string(ANTISWAY_SOURCE_DIR) + "/" + rel; }

std::string write_temp(const std::string& text) {
  char name[] = "/tmp/antisway_daemon_config_XXXXXX";
  const int fd = mkstemp(name);
  close(fd);
  std::ofstream(name) << text;
  return name;
}

std::vector<antisway::config::ConfigIssue> issues_of(const std::string& text) {
  const std::string path = write_temp(text);
  try {
    load_daemon_config(path);
  } catch (const ConfigError& e) {
    std::remove(path.c_str());
    return e.issues();
  }
  std::remove(path.c_str());
  return {};
}

TEST(DaemonConfig, TheTemplateAndTheSimulationFileLoad) {
  const DaemonConfig t = load_daemon_config(source("config/antiswayd.yaml"));
  EXPECT_EQ(t.can.interface, "can0");
  EXPECT_EQ(t.rt.loop_priority, 80);
  EXPECT_EQ(t.control.path, "/run/antisway/antiswayd.sock");
  EXPECT_DOUBLE_EQ(t.controller.scheme.pid.kp, 1800.0);
  EXPECT_EQ(t.controller.scheme.kind, antisway::control::SchemeKind::kAntisway);
  // Without controller.scheme the daemon runs its own scheme, antisway.
  const DaemonConfig s = load_daemon_config(source("config/sim/daemon-sim.yaml"));
  EXPECT_EQ(s.can.interface, "vcan0");
  EXPECT_EQ(s.controller.scheme.kind, antisway::control::SchemeKind::kAntisway);
}

// yaml-cpp keeps a repeated key's pairs and answers with the first: the loader refuses the file,
// naming the second occurrence's line and the first's.
TEST(DaemonConfig, DuplicateKeysAreRefusedWithBothLines) {
  const auto issues = issues_of("model:\n  cart_mass_kg: 38.0\n  cart_mass_kg: 40.0\n");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].line, 3);
  EXPECT_EQ(issues[0].key, "model.cart_mass_kg");
  EXPECT_NE(issues[0].message.find("duplicate key (first at line 2"), std::string::npos)
      << issues[0].message;
  const auto top = issues_of("reference:\n  speed_mps: 1.0\nreference:\n  speed_mps: 0.5\n");
  ASSERT_EQ(top.size(), 1u);
  EXPECT_EQ(top[0].line, 3);
  EXPECT_EQ(top[0].key, "reference");
}

// The list of the keys a section knows names each once (the top level's `mpc` is read by two
// readers and was listed twice).
TEST(DaemonConfig, AnUnknownTopLevelKeyListsEveryKnownKeyOnce) {
  const auto issues = issues_of("modle:\n  cart_mass_kg: 38.0\n");
  ASSERT_EQ(issues.size(), 1u);
  const std::string& m = issues[0].message;
  const auto list = m.substr(m.find("known keys here: ") + 17);
  std::vector<std::string> keys;
  std::istringstream in(list.substr(0, list.find(')')));
  for (std::string k; std::getline(in, k, ',');) keys.push_back(k.substr(k.find_first_not_of(' ')));
  ASSERT_GT(keys.size(), 10u) << m;
  for (const char* k : {"model", "mpc", "can", "drive", "antisway", "safety"}) {
    EXPECT_EQ(std::count(keys.begin(), keys.end(), k), 1) << k << " in: " << m;
  }
}

// The templates' identities of zeros are placeholders: --check-config warns for each node that
// has one (three in config/antiswayd.yaml), and not for crane-sim's real identities.
TEST(DaemonConfig, CheckConfigWarnsOfPlaceholderIdentities) {
  const std::string t = describe_daemon_config(load_daemon_config(source("config/antiswayd.yaml")));
  for (const char* node : {"drive", "inclinometer", "buttons.can"}) {
    EXPECT_NE(t.find(std::string("warning: ") + node + ".identity is the template's placeholder"),
              std::string::npos)
        << node << "\n"
        << t;
  }
  const std::string s =
      describe_daemon_config(load_daemon_config(source("config/sim/daemon-sim.yaml")));
  EXPECT_EQ(s.find("placeholder"), std::string::npos) << s;
}

TEST(DaemonConfig, SyncPeriodMustBeThePidPeriod) {
  const auto issues = issues_of("can:\n  sync_period_s: 0.002\n");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "can.sync_period_s");
  EXPECT_EQ(issues[0].line, 2);
}

// safety.drive_feedback_stale_s: in nanoseconds into the loop's configuration; at most two SYNC
// periods (one late TPDO1 would stop the crane) is refused, 0 turns it off.
TEST(DaemonConfig, TheDriveFeedbackTimeoutReachesTheLoopAndMustExceedTwoSyncs) {
  const std::string path = write_temp("safety:\n  drive_feedback_stale_s: 0.05\n");
  const DaemonConfig c = load_daemon_config(path);
  std::remove(path.c_str());
  antisway::core::RtCycleConfig cycle;
  antisway::core::apply_safety(c.safety, cycle);
  EXPECT_EQ(cycle.drive_feedback_stale_after_ns, 50'000'000u);
  // Not given (the template has it as a comment): the loop's default of 20 SYNC periods, which
  // a 10 ms cycle does not turn into an error.
  antisway::core::RtCycleConfig from_template;
  antisway::core::apply_safety(load_daemon_config(source("config/antiswayd.yaml")).safety,
                               from_template);
  EXPECT_FALSE(from_template.drive_feedback_stale_after_ns.has_value());
  EXPECT_EQ(antisway::core::RtCycleConfig::kDriveFeedbackStalePeriods, 20);
  EXPECT_TRUE(issues_of("can:\n  sync_period_s: 0.01\npid:\n  period_s: 0.01\nmpc:\n"
                        "  period_s: 0.03\n")
                  .empty());

  const auto issues = issues_of("safety:\n  drive_feedback_stale_s: 0.002\n");  // SYNC 1 ms
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "safety.drive_feedback_stale_s");
  EXPECT_NE(issues[0].message.find("two SYNC periods"), std::string::npos) << issues[0].message;
  EXPECT_TRUE(issues_of("safety:\n  drive_feedback_stale_s: 0.0021\n").empty());
  EXPECT_TRUE(issues_of("safety:\n  drive_feedback_stale_s: 0\n").empty());
  const auto negative = issues_of("safety:\n  drive_feedback_stale_s: -1\n");
  ASSERT_EQ(negative.size(), 1u);
  EXPECT_EQ(negative[0].key, "safety.drive_feedback_stale_s");
}

TEST(DaemonConfig, StandardMpcNeedsTorqueMode) {
  const auto issues = issues_of("controller:\n  scheme: mpc\ndrive:\n  mode: velocity\n");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "drive.mode");
  EXPECT_EQ(issues[0].line, 4);
}

TEST(DaemonConfig, EveryErrorAtOnceAcrossSections) {
  const auto issues = issues_of(
      "rt:\n  loop_priority: 60\n  mpc_priority: 70\nlogging:\n  level: loud\n"
      "control:\n  socket: relative.sock\nmpc:\n  control_horizon: 40\nbogus: 1\n");
  std::vector<std::string> keys;
  for (const auto& i : issues) keys.push_back(i.key);
  EXPECT_NE(std::find(keys.begin(), keys.end(), "rt.mpc_priority"), keys.end());
  EXPECT_NE(std::find(keys.begin(), keys.end(), "logging.level"), keys.end());
  EXPECT_NE(std::find(keys.begin(), keys.end(), "control.socket"), keys.end());
  EXPECT_NE(std::find(keys.begin(), keys.end(), "mpc.control_horizon"), keys.end());
  EXPECT_NE(std::find(keys.begin(), keys.end(), "bogus"), keys.end());
  EXPECT_EQ(issues.size(), 5u);
}

// The drive's CiA 402 sequences are timed in seconds from the safety section, into the
// supervisor's configuration as the daemon builds it.
// rt.catch_up_late_ticks: on unless a file turns it off; not a number.
TEST(DaemonConfig, LateTickCatchUpIsOnUnlessTurnedOff) {
  EXPECT_TRUE(load_daemon_config(source("config/antiswayd.yaml")).rt.catch_up_late_ticks);
  const std::string path = write_temp("rt:\n  catch_up_late_ticks: false\n");
  const DaemonConfig c = load_daemon_config(path);
  std::remove(path.c_str());
  EXPECT_FALSE(c.rt.catch_up_late_ticks);
  const auto issues = issues_of("rt:\n  catch_up_late_ticks: 3\n");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].key.find("catch_up_late_ticks"), std::string::npos) << issues[0].key;
}

TEST(DaemonConfig, TheDriveSequenceTimeoutsReachTheSupervisor) {
  const std::string path = write_temp(
      "safety:\n  enable_timeout_s: 4.0\n  enable_step_timeout_s: 1.5\n"
      "  fault_reset_low_s: 0.02\n  fault_reset_timeout_s: 0.8\n  fault_reset_attempts: 2\n"
      "  quick_stop_timeout_s: 3.0\n  disable_timeout_s: 2.5\n");
  const DaemonConfig c = load_daemon_config(path);
  std::remove(path.c_str());
  antisway::core::SupervisorConfig s;
  antisway::core::apply_safety(c.safety, s);
  EXPECT_DOUBLE_EQ(s.enable.sequence_timeout_s, 4.0);
  EXPECT_DOUBLE_EQ(s.enable.step_timeout_s, 1.5);
  EXPECT_DOUBLE_EQ(s.enable.fault_reset_low_s, 0.02);
  EXPECT_DOUBLE_EQ(s.enable.fault_reset_timeout_s, 0.8);
  EXPECT_EQ(s.enable.max_fault_resets, 2u);
  EXPECT_DOUBLE_EQ(s.quick_stop_timeout_s, 3.0);
  EXPECT_DOUBLE_EQ(s.disable_timeout_s, 2.5);
  // The template's values are the defaults.
  const DaemonConfig t = load_daemon_config(source("config/antiswayd.yaml"));
  antisway::core::SupervisorConfig from_template, defaults;
  antisway::core::apply_safety(t.safety, from_template);
  EXPECT_DOUBLE_EQ(from_template.enable.step_timeout_s, defaults.enable.step_timeout_s);
  EXPECT_DOUBLE_EQ(from_template.enable.sequence_timeout_s, defaults.enable.sequence_timeout_s);
  EXPECT_DOUBLE_EQ(from_template.enable.fault_reset_timeout_s,
                   defaults.enable.fault_reset_timeout_s);
  EXPECT_DOUBLE_EQ(from_template.disable_timeout_s, defaults.disable_timeout_s);
  EXPECT_DOUBLE_EQ(from_template.quick_stop_timeout_s, defaults.quick_stop_timeout_s);
}

TEST(DaemonConfig, DriveSequenceTimeoutsOutOfRangeNameTheirKey) {
  const auto issues = issues_of(
      "safety:\n  fault_reset_attempts: 0\n  disable_timeout_s: 0\n"
      "  fault_reset_low_s: 2.0\n");
  std::vector<std::string> keys;
  for (const auto& i : issues) {
    keys.push_back(i.key);
    if (i.key == "safety.disable_timeout_s") {
      EXPECT_EQ(i.line, 3);
    }
  }
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys,
            (std::vector<std::string>{"safety.disable_timeout_s", "safety.fault_reset_attempts",
                                      "safety.fault_reset_low_s"}));
}

// The whole enable sequence cannot be shorter than one of its steps, nor than its fault resets.
TEST(DaemonConfig, TheEnableTimeoutMustHoldItsStepsAndResets) {
  auto step = issues_of("safety:\n  enable_timeout_s: 1.6\n  enable_step_timeout_s: 2.0\n");
  ASSERT_EQ(step.size(), 1u);
  EXPECT_EQ(step[0].key, "safety.enable_timeout_s");
  EXPECT_EQ(step[0].line, 2);
  EXPECT_NE(step[0].message.find("enable_step_timeout_s (2 s)"), std::string::npos)
      << step[0].message;
  // 3 x (0.01 + 1.0) s = 3.03 s of resets in a 2 s sequence.
  auto resets = issues_of("safety:\n  fault_reset_timeout_s: 1.0\n");
  ASSERT_EQ(resets.size(), 1u);
  EXPECT_EQ(resets[0].key, "safety.enable_timeout_s");
  EXPECT_NE(resets[0].message.find("(3.03 s)"), std::string::npos) << resets[0].message;
  EXPECT_TRUE(
      issues_of("safety:\n  enable_timeout_s: 3.1\n  fault_reset_timeout_s: 1.0\n").empty());
}

TEST(DaemonConfig, DescribeReportsWhatTheConfigurationImplies) {
  const DaemonConfig c = load_daemon_config(source("config/sim/daemon-sim.yaml"));
  const std::string d = antisway::config::describe_daemon_config(c);
  // Pendulum period 2 pi sqrt(l / g) = 2 pi sqrt(1.5 / 9.81) = 2.457 s.
  EXPECT_NE(d.find("pendulum: period 2.45"), std::string::npos) << d;
  EXPECT_NE(d.find("discrete model poles at 1 ms"), std::string::npos);
  EXPECT_NE(d.find("discrete model poles at 24 ms"), std::string::npos);
  EXPECT_NE(d.find("bus load: "), std::string::npos);
  EXPECT_NE(d.find("MPC budget: 24 ms period"), std::string::npos);
  // Each counted frame on its own line: the drive's TPDO1 (statusword + velocity, 6 bytes:
  // 47 + 48 + 20 = 115 bits worst case) every 1 ms.
  EXPECT_NE(d.find("  drive TPDO1 0x181: 6 bytes, 1000/s, 115 bits worst case"), std::string::npos)
      << d;
  EXPECT_EQ(d.find("hoist"), std::string::npos) << "no hoist section, no hoist";
}

// A hoist section: --check-config counts its PDOs and prints the drum's scale (4096 x 20 x 1 /
// (pi x 0.2) = 130 379.7 increments per metre with the defaults), and that the travel controller
// plans on the measured rope.
TEST(DaemonConfig, CheckConfigCountsTheHoistAndSaysTheTravelFollowsItsRope) {
  const std::string path = ::testing::TempDir() + "hoist_daemon.yaml";
  {
    std::ifstream in(source("config/sim/daemon-sim.yaml"));
    std::ofstream out(path);
    out << in.rdbuf() << "\nhoist:\n  rope_length_max_m: 6\n";
  }
  const DaemonConfig c = load_daemon_config(path);
  ASSERT_TRUE(c.can.hoist.has_value());
  const std::string d = antisway::config::describe_daemon_config(c);
  for (const char* line :
       {"  hoist RPDO1 0x204: 6 bytes, 1000/s, 115 bits worst case", "  hoist TPDO1 0x184: 6 bytes",
        "  hoist TPDO2 0x284: 6 bytes", "  hoist heartbeat 0x704: 1 bytes, 10/s",
        "hoist: node 4, 130380", "soft limits 0.5..6 m", "on the rope the hoist measures",
        "slowest of 200 rebuilds for a new rope plus solves"}) {
    EXPECT_NE(d.find(line), std::string::npos) << line << "\n" << d;
  }
  EXPECT_EQ(d.find("warning: hoist"), std::string::npos) << d;  // antisway follows the rope
  {
    std::ifstream in(source("config/sim/daemon-sim.yaml"));
    std::ofstream out(path);
    out << in.rdbuf() << "\ncontroller:\n  scheme: mpc-pid\nhoist:\n  rope_length_max_m: 6\n";
  }
  const std::string paper = antisway::config::describe_daemon_config(load_daemon_config(path));
  EXPECT_NE(paper.find("warning: hoist with controller.scheme mpc-pid: the paper's scheme plans "
                       "on model.rope_length_m"),
            std::string::npos)
      << paper;
  std::remove(path.c_str());
}

// With tuning: auto the prediction horizon covers a period of the hoist's longest rope, 2 pi
// sqrt(6 / 9.81) = 4.91371 s = 204.74 MPC periods -> 205 (the model's 1.5 m rope: 103).
TEST(DaemonConfig, WithAHoistAutoTuningSizesTheHorizonForTheLongestRope) {
  const std::string path = ::testing::TempDir() + "hoist_auto_daemon.yaml";
  for (const bool hoist : {false, true}) {
    {
      std::ifstream in(source("config/sim/daemon-sim.yaml"));
      std::ofstream out(path);
      out << in.rdbuf() << "\ncontroller:\n  tuning: auto\n";
      if (hoist) out << "hoist:\n  rope_length_max_m: 6\n";
    }
    const DaemonConfig c = load_daemon_config(path);
    EXPECT_EQ(c.controller.scheme.mpc.prediction_horizon, hoist ? 205 : 103);
    EXPECT_EQ(c.controller.scheme.longest_rope_m, hoist ? 6.0 : 0.0);
  }
  std::remove(path.c_str());
}

}  // namespace
