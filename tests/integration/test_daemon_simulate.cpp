// antiswayd-sim as a process (antiswayd's code with crane-sim on the in-process bus, stepped in
// lockstep on the daemon's SYNCs, while the daemon runs in real time with its threads) through
// the paper's scenario, compared with crane-scenario's offline run of the same scheme; SIGTERM
// while the cart moves; `--check-config` on a broken file. Each simulated run takes real time
// (15 s for the scenario).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "control/controller_scheme.hpp"
#include "daemon/config/cycle_period.hpp"
#include "daemon/ctl/status.hpp"
#include "daemon/ctl/trace_csv.hpp"
#include "tests/common/near.hpp"
#include "tests/common/paper_at_cycle.hpp"
#include "tests/vcan/vcan_cycle.hpp"    // the configured files moved to another cycle
#include "tests/vcan/vcan_harness.hpp"  // Process, read_file, sleep_ms, wait_until
#include "tools/scenario/metrics.hpp"
#include "tools/scenario/scenario_config.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

using vcan_test::Process;
using vcan_test::read_file;

constexpr double kRadToDeg = 57.29577951308232;

std::string antiswayd() { return std::string(ANTISWAY_BINARY_DIR) + "/daemon/antiswayd"; }
std::string antiswayd_sim() { return std::string(ANTISWAY_BINARY_DIR) + "/tools/antiswayd-sim"; }
std::string source(const std::string& rel) { return std::string(ANTISWAY_SOURCE_DIR) + "/" + rel; }

std::string fresh_dir(const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::path(ANTISWAY_BINARY_DIR) / "tests/integration/daemon_simulate" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

// The flat JSON object write_metrics_json writes: its numbers (absent values are null: left out).
std::map<std::string, double> read_metrics(const std::string& path) {
  std::map<std::string, double> out;
  const nlohmann::json metrics = nlohmann::json::parse(read_file(path));
  for (const auto& [key, value] : metrics.items()) {
    if (value.is_number()) out[key] = value.get<double>();
  }
  return out;
}

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

using test::near;

void require_binary() {
  ASSERT_TRUE(std::filesystem::exists(antiswayd()))
      << antiswayd() << " is missing: build the antiswayd target first";
}

// config/sim/daemon-sim.yaml with `controller.scheme`: the paper's comparisons run its
// MPC-PID, the daemon's default scheme being antisway.
// The comparisons with the offline run: the loop does not catch up late ticks (nor crane-sim
// late SYNCs), so that a late tick of a loaded machine, which a real crane would feel, does not
// count against the offline run's timing; the catch-up itself is test_late_ticks_lockstep's and
// the soak's.
std::string with_scheme(const std::string& daemon_yaml, const char* scheme) {
  return daemon_yaml + "\ncontroller:\n  scheme: " + scheme +
         "\nrt:\n  catch_up_late_ticks: false\n";
}

std::string paper_scheme_config(const std::string& dir) {
  const std::string path = dir + "/antiswayd-mpc-pid.yaml";
  std::ofstream(path) << with_scheme(read_file(source("config/sim/daemon-sim.yaml")), "mpc-pid");
  return path;
}

// One trace row per SYNC that stepped the plant once: at most `expected` (+5, the run's edges),
// and with the periods crane-sim stepped through after late SYNCs ("crane-sim: ... N of them
// caught up after late SYNCs", counted over the whole run, the stop after the duration included)
// at least `expected` (-5).
void expect_rows_per_period(std::size_t rows, const std::string& log, double expected) {
  const std::size_t at = log.find("of them caught up after late SYNCs");
  ASSERT_NE(at, std::string::npos) << log;
  const std::size_t num = log.rfind(", ", at);
  const double caught_up = std::stod(log.substr(num + 2, at - num - 2));
  EXPECT_LE(static_cast<double>(rows), expected + 5.0);
  EXPECT_GE(static_cast<double>(rows) + caught_up, expected - 5.0) << "caught up " << caught_up;
}

TEST(DaemonSimulate, PaperScenarioInRealTimeMatchesCraneScenario) {
  require_binary();
  const std::string dir = fresh_dir("paper");
  Process daemon({antiswayd_sim(), "--config", paper_scheme_config(dir), "--duration", "15",
                  "--out", dir, "--control-socket", dir + "/antiswayd.sock"},
                 dir + "/antiswayd.log");
  // 15 s of scenario in real time and the controlled stop after it: generous.
  const int status = daemon.wait(180'000);
  const std::string log = read_file(dir + "/antiswayd.log");
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("supervisor: commissioning -> ready: drive in Operation enabled"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("supervisor: ready -> operating: operator button pressed"), std::string::npos);
  EXPECT_NE(log.find("supervisor: stopping -> stopped: drive disabled at rest"), std::string::npos);
  EXPECT_NE(log.find("wake-up latency: n="), std::string::npos);

  // One row per physics step (one per SYNC) of the 15 s.
  EXPECT_EQ(first_line(dir + "/trace.csv"), ctl::kTraceCsvHeader);
  const std::vector<ctl::TraceRow> trace = ctl::read_trace_csv(dir + "/trace.csv");
  expect_rows_per_period(trace.size(), log, 15000.0);
  ASSERT_FALSE(trace.empty());
  EXPECT_NEAR(trace.back().t_s, 14.999, 0.006);
  EXPECT_TRUE(std::filesystem::exists(dir + "/loop_stats.json"));
  // Plotting is a separate step of the tools (tools/main.sh runs plot_scenario.py afterwards).
  EXPECT_FALSE(std::filesystem::exists(dir + "/overview.png"));

  const std::map<std::string, double> b = read_metrics(dir + "/metrics.json");
  const scenario::RunResult offline = scenario::run_scenario(
      scenario::paper_scenario(), scenario::RunOptions{control::SchemeKind::kMpcPid, true, 1});
  const scenario::Metrics& a = offline.metrics;
  for (const auto& [key, value] : b) std::printf("daemon %-30s %g\n", key.c_str(), value);
  std::printf(
      "offline: theta %.3f residual %.3f overshoot %.3f rise %.3f rms %.4f dist %.4f "
      "dres %.3f stop %.3f force %.1f\n",
      a.max_abs_theta_deg, a.residual_sway_deg, a.overshoot_pct, a.rise_time_95_s,
      a.rms_vel_error_mps, a.disturbance_peak_dev_mps, a.disturbance_residual_sway_deg,
      a.stop_distance_m, a.peak_force_n);

  // Tolerances: test_daemon_lockstep's (device quantisation, the buttons' debounce, other noise
  // draws) widened for what the threads add. The physics itself cannot see real-time jitter (it
  // advances one period per SYNC), but the MPC does: its plan reaches the loop one tick after
  // the snapshot it was solved from (the lockstep harness solves inline, in the same tick; the
  // offline run here models that hand-over, plan_handover_ticks = 1), and on a loaded 2-core
  // machine the MPC
  // thread may be preempted for longer, so the loop runs ticks on the shifted previous plan. That
  // changes the force by a fraction of a period's worth of feedforward, so: angles within 0.15 deg
  // or 10 %, overshoot within 1 point or 20 %, times within 10 ms, velocities within 10 mm/s or 15
  // %, the stop within 5 cm or 10 %, forces within 5 %.
  EXPECT_PRED4(near, b.at("max_abs_theta_deg"), a.max_abs_theta_deg, 0.15, 0.10);
  EXPECT_PRED4(near, b.at("residual_sway_deg"), a.residual_sway_deg, 0.15, 0.10);
  EXPECT_PRED4(near, b.at("overshoot_pct"), a.overshoot_pct, 1.0, 0.20);
  EXPECT_PRED4(near, b.at("rise_time_95_s"), a.rise_time_95_s, 0.010, 0.0);
  EXPECT_PRED4(near, b.at("rms_vel_error_mps"), a.rms_vel_error_mps, 0.010, 0.15);
  EXPECT_PRED4(near, b.at("disturbance_peak_dev_mps"), a.disturbance_peak_dev_mps, 0.010, 0.15);
  EXPECT_PRED4(near, b.at("disturbance_residual_sway_deg"), a.disturbance_residual_sway_deg, 0.15,
               0.10);
  EXPECT_PRED4(near, b.at("stop_distance_m"), a.stop_distance_m, 0.05, 0.10);
  EXPECT_PRED4(near, b.at("peak_force_n"), a.peak_force_n, 5.0, 0.05);
  // The daemon's own MPC solve times are in the metrics (measured by its MPC thread).
  EXPECT_GT(b.count("mpc_solve_us_median"), 0u);
}

// At a 5 ms cycle the MPC thread's one-tick hand-over (its plan serves from the tick after its
// snapshot, the tick that starts the period runs on the previous plan) is a fifth of the 25 ms
// MPC period: offline, the paper's order overshoots 5.67 % and the same run with the hand-over
// 6.75 %; the threaded daemon 6.76 %. Against the offline run that hands over as it does, the
// daemon must match as closely as at 1 ms.
TEST(DaemonSimulate, AtFiveMillisecondsTheDaemonMatchesTheOfflineRunWithItsHandOver) {
  require_binary();
  const double cycle = 0.005;
  const std::string dir = fresh_dir("paper_5ms");
  const std::string daemon_path = dir + "/antiswayd.yaml";
  const std::string sim_path = dir + "/crane-sim.yaml";
  std::ofstream(daemon_path) << with_scheme(
      vcan_test::daemon_yaml_at_cycle(read_file(source("config/sim/daemon-sim.yaml")), cycle),
      "mpc-pid");
  std::ofstream(sim_path) << vcan_test::sim_yaml_at_cycle(
      read_file(source("config/sim/paper.yaml")), cycle);
  Process daemon({antiswayd_sim(), "--config", daemon_path, "--scenario", sim_path, "--duration",
                  "15", "--out", dir, "--control-socket", dir + "/antiswayd.sock"},
                 dir + "/antiswayd.log");
  const int status = daemon.wait(180'000);
  const std::string log = read_file(dir + "/antiswayd.log");
  ASSERT_EQ(status, 0) << log;
  const std::vector<ctl::TraceRow> trace = ctl::read_trace_csv(dir + "/trace.csv");
  expect_rows_per_period(trace.size(), log, 15.0 / cycle);
  const std::map<std::string, double> b = read_metrics(dir + "/metrics.json");

  const scenario::ScenarioFile offline = test::paper_scenario_at_cycle(cycle);
  const scenario::Metrics a =
      scenario::run_scenario(offline, scenario::RunOptions{control::SchemeKind::kMpcPid, true, 1})
          .metrics;
  std::printf("%s", log.substr(log.find("loop: ")).c_str());
  std::printf("             daemon  offline\n");
  std::printf("overshoot %8.3f %8.3f %%\n", b.at("overshoot_pct"), a.overshoot_pct);
  std::printf("theta     %8.3f %8.3f deg\n", b.at("max_abs_theta_deg"), a.max_abs_theta_deg);
  std::printf("residual  %8.3f %8.3f deg\n", b.at("residual_sway_deg"), a.residual_sway_deg);
  std::printf("stop      %8.3f %8.3f m\n", b.at("stop_distance_m"), a.stop_distance_m);

  // As at 1 ms (PaperScenarioInRealTimeMatchesCraneScenario) for what the hand-over decides;
  // a button edge reaches the MPC two debounce samples and up to an MPC period later than
  // offline: the rise time moves by up to as much, the stop by alpha times that (plus two ticks
  // for the metrics' 95 % crossing and the hand-over's first tick).
  const double edge_delay_s = 4.0 * cycle + config::mpc_period_at_cycle(0.024, cycle);
  EXPECT_PRED4(near, b.at("overshoot_pct"), a.overshoot_pct, 1.0, 0.10);
  EXPECT_PRED4(near, b.at("max_abs_theta_deg"), a.max_abs_theta_deg, 0.15, 0.10);
  EXPECT_PRED4(near, b.at("residual_sway_deg"), a.residual_sway_deg, 0.15, 0.10);
  EXPECT_PRED4(near, b.at("rise_time_95_s"), a.rise_time_95_s, edge_delay_s, 0.0);
  EXPECT_PRED4(near, b.at("stop_distance_m"), a.stop_distance_m,
               0.05 + offline.controller.reference_speed_mps * edge_delay_s, 0.10);
}

// The daemon's default scheme, antisway (config/sim/daemon-sim.yaml says none), through the
// paper's scenario in real time against crane-scenario's offline run of antisway with the
// daemon's one-tick plan hand-over: every metric within 5 %, or within the floors of the
// comparison above where a metric is near zero (0.15 deg, 1 point, 10 ms, 10 mm/s, 5 cm, 5 N).
TEST(DaemonSimulate, TheDefaultSchemeAntiswayMatchesItsOfflineRunWithinFivePercent) {
  require_binary();
  const std::string dir = fresh_dir("antisway");
  const std::string config_path = dir + "/antiswayd-antisway.yaml";
  std::ofstream(config_path) << read_file(source("config/sim/daemon-sim.yaml"))
                             << "\nrt:\n  catch_up_late_ticks: false\n";
  Process daemon({antiswayd_sim(), "--config", config_path, "--duration", "15", "--out", dir,
                  "--control-socket", dir + "/antiswayd.sock"},
                 dir + "/antiswayd.log");
  const int status = daemon.wait(180'000);
  const std::string log = read_file(dir + "/antiswayd.log");
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("scheme antisway"), std::string::npos) << log;
  // The end of --duration says so (it once said "stop requested (signal)"), the stop's phases
  // are not transitions of the state to itself, and the nodes reaching operational on a normal
  // start are no warning (overruns on a loaded machine may be).
  EXPECT_NE(log.find("-> stopping: stop requested (run duration reached)"), std::string::npos);
  EXPECT_EQ(log.find("(signal)"), std::string::npos) << log;
  EXPECT_EQ(log.find("stopping -> stopping"), std::string::npos) << log;
  EXPECT_FALSE(std::regex_search(log, std::regex("warning: [^\n]*heartbeat of node"))) << log;
  EXPECT_NE(log.find("heartbeat of node 1: state changed (operational)"), std::string::npos);
  const std::map<std::string, double> b = read_metrics(dir + "/metrics.json");
  const scenario::Metrics a =
      scenario::run_scenario(scenario::paper_scenario(),
                             scenario::RunOptions{control::SchemeKind::kAntisway, true, 1})
          .metrics;
  const std::vector<std::pair<const char*, double>> offline = {
      {"max_abs_theta_deg", a.max_abs_theta_deg},
      {"residual_sway_deg", a.residual_sway_deg},
      {"overshoot_pct", a.overshoot_pct},
      {"rise_time_95_s", a.rise_time_95_s},
      {"rms_vel_error_mps", a.rms_vel_error_mps},
      {"disturbance_peak_dev_mps", a.disturbance_peak_dev_mps},
      {"disturbance_residual_sway_deg", a.disturbance_residual_sway_deg},
      {"stop_distance_m", a.stop_distance_m},
      {"peak_force_n", a.peak_force_n}};
  const std::map<std::string, double> floors = {{"max_abs_theta_deg", 0.15},
                                                {"residual_sway_deg", 0.15},
                                                {"overshoot_pct", 1.0},
                                                {"rise_time_95_s", 0.010},
                                                {"rms_vel_error_mps", 0.010},
                                                {"disturbance_peak_dev_mps", 0.010},
                                                {"disturbance_residual_sway_deg", 0.15},
                                                {"stop_distance_m", 0.05},
                                                {"peak_force_n", 5.0}};
  std::printf("%-30s %10s %10s\n", "antisway", "daemon", "offline");
  for (const auto& [key, value] : offline) {
    std::printf("%-30s %10.4f %10.4f\n", key, b.at(key), value);
    EXPECT_PRED4(near, b.at(key), value, floors.at(key), 0.05) << key;
  }
}

void signal_while_moving_stops_without_sway(int signal_number, const std::string& name) {
  require_binary();
  const std::string dir = fresh_dir(name);
  const std::string log_path = dir + "/antiswayd.log";
  // The paper's crane and button timeline without the disturbance (a constant 500 N from 9 s
  // would push the cart again once the drive is disabled).
  const std::string scenario_path = dir + "/no-disturbance.yaml";
  {
    std::string text = read_file(source("config/sim/paper.yaml"));
    text = std::regex_replace(text, std::regex("disturbances:\\s*\\n\\s*- \\{[^}]*\\}[^\\n]*"),
                              "disturbances: []");
    ASSERT_NE(text.find("disturbances: []"), std::string::npos) << text;
    std::ofstream(scenario_path) << text;
  }
  Process daemon({antiswayd_sim(), "--config", source("config/sim/daemon-sim.yaml"), "--scenario",
                  scenario_path, "--out", dir, "--control-socket", dir + "/antiswayd.sock"},
                 log_path);
  // The scenario presses the button at 1 s of crane time; the cart cruises at 1 m/s from ~2 s.
  ASSERT_TRUE(vcan_test::wait_until(
      [&] { return read_file(log_path).find("ready -> operating") != std::string::npos; }, 60'000))
      << read_file(log_path);
  // `antiswayctl status` while cruising: every node operational, its last heartbeat at most a
  // few producer periods (100 ms, 0x1017) old (the status is assembled on the main thread).
  {
    const std::string status_path = dir + "/status.json";
    Process ctl({std::string(ANTISWAY_BINARY_DIR) + "/tools/antiswayctl", "--socket",
                 dir + "/antiswayd.sock", "status", "--json"},
                status_path);
    ASSERT_EQ(ctl.wait(20'000), 0) << read_file(status_path);
    const antisway::ctl::DaemonStatus st = antisway::ctl::parse_status_json(read_file(status_path));
    for (const antisway::ctl::NodeStatus* n : {&st.drive, &st.inclinometer, &st.io}) {
      EXPECT_EQ(n->nmt_state.view(), "operational") << read_file(status_path);
      EXPECT_GE(n->heartbeat_age_ns, 0) << read_file(status_path);
      EXPECT_LT(n->heartbeat_age_ns, 1'000'000'000) << read_file(status_path);
    }
  }
  vcan_test::sleep_ms(2000);
  daemon.signal(signal_number);
  const int status = daemon.wait(120'000);
  const std::string log = read_file(log_path);
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find(name + ": controlled stop"), std::string::npos) << log;
  EXPECT_NE(log.find("operating -> stopping: stop requested (signal)"), std::string::npos);
  EXPECT_NE(log.find("stopping -> stopped: drive disabled at rest"), std::string::npos);
  // CiA 402: Disable voltage leaves the drive in Switch on disabled (statusword 0x0250).
  EXPECT_NE(log.find("drive statusword 0x0250 (Switch on disabled)"), std::string::npos);

  const std::vector<ctl::TraceRow> trace = ctl::read_trace_csv(dir + "/trace.csv");
  ASSERT_GT(trace.size(), 3000u);
  // The stop request sets the reference to 0 while the button is still held (released at 6 s).
  std::size_t stop_row = 0;
  for (std::size_t i = 1; i < trace.size(); ++i) {
    if (trace[i].t_s > 1.5 && trace[i - 1].w_mps > 0.5 && trace[i].w_mps == 0.0) {
      stop_row = i;
      break;
    }
  }
  ASSERT_GT(stop_row, 0u) << "no stop found in the trace";
  const ctl::TraceRow& at_stop = trace[stop_row];
  EXPECT_LT(at_stop.t_s, 6.0) << "the stop came after the button's release";
  EXPECT_GT(at_stop.cart_vel_mps, 0.5) << "the cart was not moving at the stop request";
  double max_theta_after = 0.0;
  for (std::size_t i = stop_row; i < trace.size(); ++i) {
    max_theta_after = std::max(max_theta_after, std::abs(trace[i].theta_rad));
  }
  const double omega = std::sqrt(9.81 / 1.5);  // config/sim/paper.yaml's crane: l = 1.5 m
  const ctl::TraceRow& last = trace.back();
  const double amplitude = std::hypot(last.theta_rad, last.theta_dot_radps / omega);
  const double abrupt = at_stop.cart_vel_mps * omega / 9.81;
  std::printf(
      "stop at t=%.3f s from %.3f m/s: distance %.3f m, max |theta| after %.2f deg, "
      "residual amplitude %.2f deg (an abrupt stop: %.2f deg), at rest at t=%.3f s\n",
      at_stop.t_s, at_stop.cart_vel_mps, last.cart_pos_m - at_stop.cart_pos_m,
      max_theta_after * kRadToDeg, amplitude * kRadToDeg, abrupt * kRadToDeg, last.t_s);
  // At rest by the default scheme's rule, which the controlled stop ends on (antisway's
  // at_rest: cart under 1 cm/s, swing under 5 mm for 0.25 s), checked on the true plant state
  // with twice the swing for the estimate's error (the rule's own release threshold); the
  // controlled stop leaves at most a quarter of an abrupt stop's sway.
  EXPECT_LT(std::abs(last.cart_vel_mps), 0.01);
  EXPECT_LT(1.5 * amplitude, 0.010);
  EXPECT_LT(amplitude, 0.25 * abrupt);
  EXPECT_GT(last.cart_pos_m, at_stop.cart_pos_m);  // braked forward, not reversed past the start
  std::printf(
      "FAULT-ROW %s: reaction - ms (next tick), stop distance %.3f m, residual sway %.2f deg\n",
      name.c_str(), last.cart_pos_m - at_stop.cart_pos_m, amplitude * kRadToDeg);
}

TEST(DaemonSimulate, SigtermWhileMovingStopsWithoutSwayDisablesTheDriveAndExitsZero) {
  signal_while_moving_stops_without_sway(SIGTERM, "SIGTERM");
}

TEST(DaemonSimulate, SigintWhileMovingStopsWithoutSwayDisablesTheDriveAndExitsZero) {
  signal_while_moving_stops_without_sway(SIGINT, "SIGINT");
}

// Without --duration the run is the scenario's scenario.duration_s, then the controlled stop:
// the README's simulated run ends by itself with its trace and exit 0.
TEST(DaemonSimulate, WithoutDurationTheRunEndsAtTheScenariosEnd) {
  require_binary();
  const std::string dir = fresh_dir("scenario_end");
  const std::string scenario_path = dir + "/short.yaml";
  {
    std::string text = read_file(source("config/sim/paper.yaml"));
    text =
        std::regex_replace(text, std::regex("scenario:\\s*\\n"), "scenario:\n  duration_s: 3.0\n");
    text = std::regex_replace(text, std::regex("disturbances:\\s*\\n\\s*- \\{[^}]*\\}[^\\n]*"),
                              "disturbances: []");
    text = std::regex_replace(text, std::regex("press_s: 1.0, release_s: 6.0"),
                              "press_s: 0.5, release_s: 1.5");
    ASSERT_NE(text.find("duration_s: 3.0"), std::string::npos) << text;
    ASSERT_NE(text.find("release_s: 1.5"), std::string::npos) << text;
    std::ofstream(scenario_path) << text;
  }
  const std::string log_path = dir + "/antiswayd.log";
  Process daemon({antiswayd_sim(), "--config", source("config/sim/daemon-sim.yaml"), "--scenario",
                  scenario_path, "--out", dir, "--control-socket", dir + "/antiswayd.sock"},
                 log_path);
  const int status = daemon.wait(120'000);
  const std::string log = read_file(log_path);
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("running the scenario's 3 s"), std::string::npos) << log;
  EXPECT_NE(log.find("stop requested (run duration reached)"), std::string::npos) << log;
  EXPECT_NE(log.find("stopping -> stopped: drive disabled at rest"), std::string::npos) << log;
  // One row per SYNC of the scenario's 3 s.
  const std::vector<ctl::TraceRow> trace = ctl::read_trace_csv(dir + "/trace.csv");
  expect_rows_per_period(trace.size(), log, 3000.0);
}

TEST(DaemonCheckConfig, BrokenFileReportsEveryErrorWithLineAndKeyAndExitsTwo) {
  require_binary();
  const std::string dir = fresh_dir("check_config");
  const std::string path = dir + "/broken.yaml";
  {
    std::ofstream f(path);
    f << "can:\n"                  // 1
         "  interface: vcan0\n"    // 2
         "  bitrate_bps: -5\n"     // 3
         "drive:\n"                // 4
         "  node_id: 300\n"        // 5
         "rt:\n"                   // 6
         "  loop_priority: 150\n"  // 7
         "  bogus_key: 1\n";       // 8
  }
  Process check({antiswayd(), "--config", path, "--check-config"}, dir + "/out.log");
  EXPECT_EQ(check.wait(30'000), 2);
  const std::string out = read_file(dir + "/out.log");
  EXPECT_NE(out.find(path + ":3:"), std::string::npos) << out;
  EXPECT_NE(out.find("can.bitrate_bps"), std::string::npos) << out;
  EXPECT_NE(out.find(path + ":5:"), std::string::npos) << out;
  EXPECT_NE(out.find("drive.node_id"), std::string::npos) << out;
  EXPECT_NE(out.find(path + ":7:"), std::string::npos) << out;
  EXPECT_NE(out.find("rt.loop_priority"), std::string::npos) << out;
  EXPECT_NE(out.find(path + ":8:"), std::string::npos) << out;
  EXPECT_NE(out.find("rt.bogus_key"), std::string::npos) << out;
}

TEST(DaemonCheckConfig, ValidFileDescribesWhatItImpliesAndExitsZero) {
  require_binary();
  const std::string dir = fresh_dir("check_config_ok");
  Process check({antiswayd(), "--config", source("config/sim/daemon-sim.yaml"), "--check-config"},
                dir + "/out.log");
  EXPECT_EQ(check.wait(60'000), 0);
  const std::string out = read_file(dir + "/out.log");
  // l = 1.5 m: T = 2 pi sqrt(l / g) = 2.4569 s.
  EXPECT_NE(out.find("period 2.4569"), std::string::npos) << out;
  EXPECT_NE(out.find("bus load"), std::string::npos) << out;
}

// The templates' own header says how to check a file: that command, with the template for FILE,
// must work as written (it once said `antiswayd --check-config FILE`, which is refused).
TEST(DaemonCheckConfig, TheTemplatesCheckCommandWorksAsWritten) {
  require_binary();
  for (const char* name : {"config/antiswayd.yaml", "config/commissioning.yaml"}) {
    const std::string text = read_file(source(name));
    const std::smatch m = [&] {
      std::smatch found;
      std::regex_search(text, found, std::regex("antiswayd ([-a-z ]*FILE[-a-z ]*)"));
      return found;
    }();
    ASSERT_FALSE(m.empty()) << name << " has no antiswayd command in its header";
    std::vector<std::string> argv{antiswayd()};
    std::istringstream words(m[1].str());
    for (std::string w; words >> w;) argv.push_back(w == "FILE" ? source(name) : w);
    const std::string dir = fresh_dir("template_check");
    Process check(argv, dir + "/out.log");
    EXPECT_EQ(check.wait(60'000), 0) << name << ": " << m[0] << "\n" << read_file(dir + "/out.log");
    EXPECT_NE(read_file(dir + "/out.log").find("bus load"), std::string::npos) << name;
  }
}

// The production daemon has no simulator: --simulate is refused with the program that has it,
// and a usage error exits 2 with the option named (CLI11).
TEST(DaemonCommandLine, SimulateIsRefusedWithTheProgramThatHasIt) {
  require_binary();
  const std::string dir = fresh_dir("simulate_refused");
  Process sim({antiswayd(), "--config", source("config/sim/daemon-sim.yaml"), "--simulate"},
              dir + "/out.log");
  EXPECT_EQ(sim.wait(30'000), 2);
  EXPECT_NE(read_file(dir + "/out.log").find("antiswayd-sim"), std::string::npos)
      << read_file(dir + "/out.log");
  Process bad({antiswayd(), "--config", source("config/sim/daemon-sim.yaml"), "--duration", "-1"},
              dir + "/bad.log");
  EXPECT_EQ(bad.wait(30'000), 2);
  EXPECT_NE(read_file(dir + "/bad.log").find("--duration"), std::string::npos)
      << read_file(dir + "/bad.log");
}

}  // namespace
}  // namespace antisway
