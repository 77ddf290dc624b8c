// antiswayd and crane-sim as two processes on vcan0, in lockstep (crane-sim steps its physics on
// each SYNC the daemon sends): the paper's scenario end to end, compared with crane-scenario's
// offline run of the same scheme; then SIGTERM while the cart moves: a controlled stop, the drive
// disabled as candump shows it (RPDO1 controlword 0x0000 on 0x201, statusword 0x0250 on 0x181),
// exit status 0.
//
// Inside the VM (tools/with-vcan.sh on a kernel without CAN) timing is poor: wake-ups up to
// 180 ms late. In lockstep the physics advances only per SYNC, so the metrics hold even when the
// daemon's ticks are late; only the test's own timeouts must be generous. The daemon runs with
// config/sim/daemon-sim.yaml plus one rt section that keeps late ticks from counting as a fault
// (the fault exists to protect a real crane from a stalling loop; here the simulated crane waits).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "control/controller_scheme.hpp"
#include "daemon/config/cycle_period.hpp"
#include "daemon/ctl/control_client.hpp"
#include "daemon/ctl/status.hpp"
#include "daemon/ctl/trace_csv.hpp"
#include "tests/common/near.hpp"
#include "tests/common/paper_at_cycle.hpp"
#include "tests/vcan/vcan_cycle.hpp"
#include "tests/vcan/vcan_harness.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/crane_sim/sim_scenario.hpp"
#include "tools/scenario/metrics.hpp"
#include "tools/scenario/scenario_config.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

using namespace vcan_test;

constexpr double kRadToDeg = 57.29577951308232;

std::string antiswayd_path() { return binary_dir() + "/daemon/antiswayd"; }

// Not in the work directory: inside the VM the build tree is on 9p, which has no Unix sockets.
// On tmpfs: inside the VM both the build tree and (for a checkout under /tmp) /tmp are the host's
// files over 9p, where binding a Unix socket fails (ENXIO); /dev/shm is the VM's own tmpfs.
std::string socket_path() {
  return "/dev/shm/antiswayd-vcan-test-" + std::to_string(getpid()) + ".sock";
}

// config/sim/daemon-sim.yaml with the wall-clock watchdogs relaxed for the VM (see the file
// comment): overruns never fault, a late tick does not catch up the periods it missed (crane-sim
// steps once per SYNC however late it comes: a real crane would run through them), and the
// staleness and heartbeat limits (20 ms for the inclinometer, 100 ms for the buttons, 250 ms
// heartbeats both ways) become 2 s, because crane-sim, a process of its own, may not run for 150 ms
// there while its physics waits. The scheme is the paper's MPC-PID (the daemon's default is
// antisway, compared with its offline run in-process by test_daemon_simulate): this test reproduces
// the paper on the bus.
std::string daemon_config(const std::string& dir) {
  const std::string path = dir + "/daemon-vcan.yaml";
  std::string text = read_file(source_dir() + "/config/sim/daemon-sim.yaml");
  text = std::regex_replace(text, std::regex("stale_after_s: [0-9.]+"), "stale_after_s: 2.0");
  text = std::regex_replace(text, std::regex("heartbeat_timeout_ms: [0-9]+"),
                            "heartbeat_timeout_ms: 2000");
  std::ofstream(path) << daemon_yaml_at_cycle(text)
                      << "\nrt:\n  overrun_fault_count: 100000\n  overrun_window_s: 0.001\n"
                      << "  catch_up_late_ticks: false\n"
                      << "safety:\n  enable_timeout_s: 20.0\n  drive_feedback_stale_s: 2.0\n"
                      << "controller:\n  scheme: mpc-pid\n";
  return path;
}

using test::near;

struct Processes {
  Process sim;
  Process daemon;
  std::string sim_log, daemon_log;
};

// crane-sim first (it boots its nodes and waits for SYNCs), then the daemon, which commissions
// the nodes by SDO and starts the loop.
void start(Processes& r, const std::string& dir, const std::string& scenario,
           const std::vector<std::string>& daemon_args) {
  r.sim_log = dir + "/crane-sim.log";
  r.daemon_log = dir + "/antiswayd.log";
  const std::string sim_path = dir + "/crane-sim-at-cycle.yaml";
  std::ofstream(sim_path) << sim_yaml_at_cycle(read_file(scenario));
  r.sim = Process(
      {crane_sim_path(), "--interface", interface_name(), "--scenario", sim_path, "--lockstep"},
      r.sim_log);
  ASSERT_TRUE(
      wait_until([&] { return read_file(r.sim_log).find(" on ") != std::string::npos; }, 60'000))
      << read_file(r.sim_log);
  std::vector<std::string> argv = {antiswayd_path(), "--config", daemon_config(dir),
                                   "--control-socket", socket_path()};
  argv.insert(argv.end(), daemon_args.begin(), daemon_args.end());
  r.daemon = Process(argv, r.daemon_log);
}

TEST(VcanDaemon, PaperScenarioInLockstepMatchesCraneScenario) {
  const std::string dir = work_dir("daemon_paper");
  Processes r;
  start(r, dir, source_dir() + "/config/sim/paper.yaml",
        {"--duration", "15", "--out", dir + "/out"});
  // 15 s of crane time; in the VM the loop may run several times slower than real time.
  const int status = r.daemon.wait(400'000);
  const std::string log = read_file(r.daemon_log);
  ASSERT_EQ(status, 0) << log << "\ncrane-sim:\n" << read_file(r.sim_log);
  r.sim.terminate(10'000);
  EXPECT_NE(log.find("supervisor: ready -> operating: operator button pressed"), std::string::npos)
      << log;
  EXPECT_NE(log.find("supervisor: stopping -> stopped: drive disabled at rest"), std::string::npos);
  std::printf("%s", log.substr(log.find("loop: ")).c_str());

  // The daemon's trace holds its state estimate (the true state is in crane-sim's process).
  const std::vector<ctl::TraceRow> trace = ctl::read_trace_csv(dir + "/out/trace.csv");
  const double cycle = cycle_s();
  // One row per tick, stamped with the loop's period count: the periods late ticks caught up
  // (the exit summary's "late ticks: N (they caught up M missed periods)") have no row.
  const std::size_t at = log.find("they caught up ");
  ASSERT_NE(at, std::string::npos) << log;
  const double caught_up = std::stod(log.substr(at + std::string("they caught up ").size()));
  EXPECT_NEAR(static_cast<double>(trace.size()) + caught_up, static_cast<double>(ticks_for(15.0)),
              5.0);
  const crane_sim::SimScenario sim =
      crane_sim::load_sim_scenario(source_dir() + "/config/sim/paper.yaml");
  const scenario::Metrics b =
      scenario::compute_metrics(trace, scenario::metric_windows(sim, 1.0, 15.0), {});
  // The offline run at the same cycle (MPC period and inclinometer delay moved the same way),
  // with the MPC thread's one-tick hand-over of each plan, as the daemon runs.
  const scenario::ScenarioFile offline = test::paper_scenario_at_cycle(cycle);
  const scenario::Metrics a =
      scenario::run_scenario(offline, scenario::RunOptions{control::SchemeKind::kMpcPid, true, 1})
          .metrics;
  std::printf("cycle %.0f ms (MPC %.0f ms)\n", cycle * 1e3,
              config::mpc_period_at_cycle(kBaseMpcPeriodS, cycle) * 1e3);
  std::printf("          %10s %10s\n", "daemon", "offline");
  std::printf("theta     %10.3f %10.3f deg\n", b.max_abs_theta_deg, a.max_abs_theta_deg);
  std::printf("residual  %10.3f %10.3f deg\n", b.residual_sway_deg, a.residual_sway_deg);
  std::printf("overshoot %10.3f %10.3f %%\n", b.overshoot_pct, a.overshoot_pct);
  std::printf("rise      %10.3f %10.3f s\n", b.rise_time_95_s, a.rise_time_95_s);
  std::printf("rms       %10.4f %10.4f m/s\n", b.rms_vel_error_mps, a.rms_vel_error_mps);
  std::printf("dist peak %10.4f %10.4f m/s\n", b.disturbance_peak_dev_mps,
              a.disturbance_peak_dev_mps);
  std::printf("dist res  %10.3f %10.3f deg\n", b.disturbance_residual_sway_deg,
              a.disturbance_residual_sway_deg);
  std::printf("stop      %10.3f %10.3f m\n", b.stop_distance_m, a.stop_distance_m);
  std::printf("force     %10.1f %10.1f N\n", b.peak_force_n, a.peak_force_n);

  // Tolerances: test_daemon_simulate's (same daemon, same crane-sim, the MPC thread's plan a
  // tick or more after its snapshot), widened because these metrics come from the daemon's
  // estimate, not the true state: the Kalman estimate carries the sensors' noise (0.02 deg on
  // theta, 1 mm/s on the velocity, quantised to 0.01 deg and encoder increments) into the
  // peak-based metrics, and a payload velocity formed from estimated theta_dot. The frames
  // themselves arrive per SYNC whatever the timing, so there is no timing allowance.
  EXPECT_PRED4(near, b.max_abs_theta_deg, a.max_abs_theta_deg, 0.2, 0.10);
  EXPECT_PRED4(near, b.residual_sway_deg, a.residual_sway_deg, 0.2, 0.15);
  EXPECT_PRED4(near, b.overshoot_pct, a.overshoot_pct, 1.5, 0.25);
  // The rise time is the one metric the MPC thread's timing shows in: the press reaches the MPC
  // two debounce samples late, its first plan comes at the next MPC period boundary (up to a
  // period after the offline run's, see test_cycle_periods), one tick after its snapshot (the
  // offline run models that hand-over, RunOptions::plan_handover_ticks); a plan the MPC thread
  // delivers late
  // (its wake-up latency plus the solve, in the VM) leaves the loop on the shifted plan for as
  // long, which in lockstep lasts at most as long in crane time. Allowed: those, with the
  // latency this run measured.
  const double mpc_period = config::mpc_period_at_cycle(kBaseMpcPeriodS, cycle);
  const double rise_slack = 3.0 * cycle + mpc_period + vm_slack_s(run_max_wakeup_s(log));
  std::printf("rise time slack %.3f s\n", rise_slack);
  EXPECT_PRED4(near, b.rise_time_95_s, a.rise_time_95_s, rise_slack, 0.0);
  EXPECT_PRED4(near, b.rms_vel_error_mps, a.rms_vel_error_mps, 0.015, 0.25);
  EXPECT_PRED4(near, b.disturbance_peak_dev_mps, a.disturbance_peak_dev_mps, 0.015, 0.15);
  // After the push the cart sticks (150 N of static friction) while the load swings, and rope
  // damping alone decays that swing: its size depends on the very tick the cart sticks at, which
  // the MPC thread's plan timing in the VM moves by a tick or two. Allowed: 0.5 deg.
  EXPECT_PRED4(near, b.disturbance_residual_sway_deg, a.disturbance_residual_sway_deg, 0.5, 0.15);
  // The stop starts only when the release reaches the MPC: the I/O module's debounce (two more
  // samples than offline), the next MPC period boundary and the hand-over tick, and a plan the
  // MPC thread delivers later still
  // by its wake-up latency; until then the cart keeps alpha. Allowed: alpha times that delay, with
  // the latency this run measured (one run at 5 ms travelled 0.053 m further than offline).
  const double worst_wakeup_s =
      std::max(run_max_wakeup_s(log).value_or(0.0), calibrated_max_wakeup_s());
  const double release_delay_s = 3.0 * cycle + mpc_period + 2.0 * worst_wakeup_s;
  const double stop_slack_m = std::max(0.05, 0.10 * a.stop_distance_m) +
                              offline.controller.reference_speed_mps * release_delay_s;
  std::printf("stop distance slack %.3f m\n", stop_slack_m);
  EXPECT_NEAR(b.stop_distance_m, a.stop_distance_m, stop_slack_m);
  EXPECT_PRED4(near, b.peak_force_n, a.peak_force_n, 5.0, 0.05);
}

TEST(VcanDaemon, SigtermWhileMovingStopsDisablesTheDriveInCandumpAndExitsZero) {
  const std::string dir = work_dir("daemon_sigterm");
  // The paper's crane and buttons without the constant 500 N from 9 s, which would push the cart
  // again once the drive is disabled.
  const std::string scenario = dir + "/no-disturbance.yaml";
  {
    std::string text = read_file(source_dir() + "/config/sim/paper.yaml");
    text = std::regex_replace(text, std::regex("disturbances:\\s*\\n\\s*- \\{[^}]*\\}[^\\n]*"),
                              "disturbances: []");
    ASSERT_NE(text.find("disturbances: []"), std::string::npos);
    std::ofstream(scenario) << text;
  }
  Candump dump(dir + "/candump.log");
  dump.start();
  Processes r;
  start(r, dir, scenario, {"--out", dir + "/out"});
  ASSERT_TRUE(wait_until(
      [&] { return read_file(r.daemon_log).find("ready -> operating") != std::string::npos; },
      120'000))
      << read_file(r.daemon_log);
  // The button is pressed at 1 s of crane time (loop ticks, one SYNC each): SIGTERM once the
  // loop has run 3 s, cruising at about 1 m/s. The loop's tick count comes from the control socket.
  ASSERT_TRUE(wait_until(
      [&] {
        try {
          const std::string reply =
              ctl::control_request(socket_path(), "status", std::chrono::milliseconds(2000));
          return !ctl::is_error_reply(reply) &&
                 ctl::parse_status_json(reply).loop.ticks >= ticks_for(3.0);
        } catch (const std::exception&) {
          return false;
        }
      },
      120'000))
      << read_file(r.daemon_log);
  r.daemon.signal(SIGTERM);
  const int status = r.daemon.wait(300'000);
  const std::string log = read_file(r.daemon_log);
  dump.stop();
  r.sim.terminate(10'000);
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("SIGTERM: controlled stop"), std::string::npos) << log;
  EXPECT_NE(log.find("operating -> stopping: stop requested (signal)"), std::string::npos);
  // The controlled stop ends either at rest (cart < 1 cm/s, sway amplitude < 2 deg) or, when the
  // rope's own damping takes longer than safety.stop_max_duration_s to bring the last ~2 deg of
  // sway below that limit, with the drive's quick stop of the (then nearly resting) cart. Both
  // end with the drive disabled.
  EXPECT_TRUE(log.find("stopping -> stopped: drive disabled at rest") != std::string::npos ||
              log.find("stopping -> stopped: quick stop ended: drive disabled") !=
                  std::string::npos)
      << log;

  // candump: the daemon's RPDO1 to the drive ends with controlword 0x0000 (Disable voltage) and
  // the drive's TPDO1 then reports statusword 0x0250 (Switch on disabled), both little endian.
  const std::vector<std::string> rpdo = dump.frames_with_ids({"201"});
  const std::vector<std::string> tpdo = dump.frames_with_ids({"181"});
  ASSERT_FALSE(rpdo.empty());
  ASSERT_FALSE(tpdo.empty());
  EXPECT_EQ(rpdo.back().substr(4, 4), "0000") << rpdo.back();
  EXPECT_EQ(tpdo.back().substr(4, 4), "5002") << tpdo.back();
  // Before the stop the drive was in Operation enabled: statusword & 0x006F == 0x0027 (CiA 402).
  EXPECT_NE(std::find_if(tpdo.begin(), tpdo.end(),
                         [](const std::string& f) {
                           const unsigned sw = std::stoul(f.substr(4, 2), nullptr, 16) |
                                               (std::stoul(f.substr(6, 2), nullptr, 16) << 8);
                           return (sw & 0x006Fu) == 0x0027u;
                         }),
            tpdo.end());

  // The daemon's estimate: moving at the request, at rest at the end.
  const std::vector<ctl::TraceRow> trace = ctl::read_trace_csv(dir + "/out/trace.csv");
  std::size_t stop_row = 0;
  for (std::size_t i = 1; i < trace.size(); ++i) {
    if (trace[i].t_s > 1.5 && trace[i - 1].w_mps > 0.5 && trace[i].w_mps == 0.0) {
      stop_row = i;
      break;
    }
  }
  ASSERT_GT(stop_row, 0u) << "no stop in the trace";
  const ctl::TraceRow& at_stop = trace[stop_row];
  EXPECT_LT(at_stop.t_s, 6.0);
  EXPECT_GT(at_stop.cart_vel_mps, 0.5);
  const double omega = std::sqrt(9.81 / 1.5);
  const ctl::TraceRow& last = trace.back();
  const double amplitude = std::hypot(last.theta_rad, last.theta_dot_radps / omega);
  const double abrupt = at_stop.cart_vel_mps * omega / 9.81;
  std::printf(
      "stop at t=%.3f s from %.3f m/s: distance %.3f m, residual amplitude %.2f deg "
      "(abrupt stop: %.2f deg)\n",
      at_stop.t_s, at_stop.cart_vel_mps, last.cart_pos_m - at_stop.cart_pos_m,
      amplitude * kRadToDeg, abrupt * kRadToDeg);
  EXPECT_LT(std::abs(last.cart_vel_mps), 0.01);
  EXPECT_LT(amplitude, 0.25 * abrupt);
}

}  // namespace
}  // namespace antisway
