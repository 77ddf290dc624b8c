// The faults of issue 6 marked *vcan*, end to end on vcan0: antiswayd and crane-sim as two
// processes in lockstep (crane-sim steps its physics on each SYNC), candump recording the bus,
// crane-sim's --trace giving the true plant per physics step. Each test drives the cart at about
// 1 m/s (the forward button pressed with `cansend vcan0 203#01`), then a fault from
// config/sim/faults/*.yaml strikes at 4 s of crane time (or the daemon is killed), and the test
// checks the reaction on the bus, in the daemon's log and status, and in the plant.
//
// Each measured reaction is printed as one line
//   FAULT-ROW <row>: reaction <ms> ms, stop distance <m> m, residual sway <deg> deg
// reaction: from the injection seen in candump (the drive's last frame, its EMCY, the
// inclinometer's last or first wrong frame, the daemon's last frame) to the daemon's reaction
// seen in candump (controlword change on 0x201, NMT) or, when the reaction shows on the bus
// only later or not at all, to the log line that reports it (its wall-clock stamp, written by
// the logging thread: an upper bound); for the SIGKILL, to the drive's EMCY 0x8130.
// Stop distance and residual sway come from crane-sim's trace, in crane time.
//
// Inside the VM (tools/with-vcan.sh on a kernel without CAN) wake-ups are up to 180 ms late and
// the loop runs slower than real time. Lockstep keeps the physics per SYNC; the wall-clock limits
// (heartbeat and staleness timeouts) are set well above the VM's stalls, and reaction times are
// asserted only against those timeouts plus generous margins. Because crane time never runs
// faster than the wall clock (at most one SYNC per millisecond, and the free run below is
// wall-clock paced), a wall-clock timeout bounds the crane time it lasts, which the stop distance
// limits use.
//
// SIGKILL (and the drive's cut cable, once the drive has faulted) leave the plant without SYNCs
// from a master that is gone: crane-sim runs with --free-run-after-ms, so its physics goes on on
// the wall clock and the drive's own reaction to the lost master heartbeat moves the cart.

#include <gtest/gtest.h>
#include <time.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/ctl/control_client.hpp"
#include "daemon/ctl/status.hpp"
#include "tests/vcan/vcan_cycle.hpp"
#include "tests/vcan/vcan_harness.hpp"

namespace antisway {
namespace {

using namespace vcan_test;

constexpr double kRadToDeg = 57.29577951308232;
// The simulated crane (config/sim/paper.yaml's plant): rope 1.5 m, cart 49.4 kg + payload 10 kg,
// 150 N of Coulomb friction.
constexpr double kGravity = 9.81;
const double kOmega = std::sqrt(kGravity / 1.5);  // 2.557 rad/s
const double kHalfPeriodS = M_PI / kOmega;        // 1.229 s: the ZV shaper's delay
// A cart the drive no longer pushes (Fault, coasting) decelerates by the sliding friction: the
// centre of mass of cart and payload at 150 N / 59.4 kg = 2.53 m/s^2; the payload swinging ahead
// pulls the cart by at most m g theta (25 N at 15 deg), so the cart itself by at least
// (150 - 25) / 49.4 = 2.5 m/s^2. Limits use 2.0 m/s^2.
constexpr double kCoastDecelMinMps2 = 2.0;
// Position offsets between cart and centre of mass while the payload swings: l sin(theta) m/(M+m)
// = 1.5 * 0.26 * 10 / 59.4 = 0.07 m at 15 deg; allowed 0.15 m.
constexpr double kSwayPositionSlackM = 0.15;

// Timeouts of the VM configuration (see daemon_config()).
constexpr int kDriveHeartbeatTimeoutMs = 2000;   // the daemon's consumer of the drive
constexpr int kMasterHeartbeatTimeoutMs = 2000;  // the drive's consumer of the daemon (0x1016)
constexpr int kMasterHeartbeatPeriodMs = 100;    // can.master_heartbeat_ms
constexpr double kInclinometerStaleS = 1.0;
constexpr double kDriveFeedbackStaleS = 1.5;  // safety.drive_feedback_stale_s
constexpr double kFaultAtS = 4.0;             // config/sim/faults/*.yaml

std::string antiswayd_path() { return binary_dir() + "/daemon/antiswayd"; }
std::string antiswayctl_path() { return binary_dir() + "/tools/antiswayctl"; }
// The drive faults (rows 1, 2, 4) are about the drive's and the daemon's reactions, not the
// controller: they run the ZV-shaped reference (zv-pid; in CSV the drive follows it), which the
// loop computes per tick, so that in lockstep it does not depend on the VM's timing at all. The
// MPC thread plans on the wall clock; in the loaded TCG VM its plans were seen to expire (96
// ticks old) during the acceleration, which is a fault row of its own, not these. The
// inclinometer rows need the sway feedback and run the paper's mpc-pid (named, the daemon's
// default being antisway, whose at-rest rule the supervisor would take over).
constexpr const char* kZvPidController = "controller:\n  scheme: zv-pid\n";
constexpr const char* kMpcPidController = "controller:\n  scheme: mpc-pid\n";

std::string scenario_path(const std::string& name) {
  return source_dir() + "/config/sim/faults/" + name + ".yaml";
}

// On the VM's own tmpfs (see test_vcan_daemon.cpp: 9p has no Unix sockets).
std::string socket_path() {
  return "/dev/shm/antiswayd-vcan-faults-" + std::to_string(getpid()) + ".sock";
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "daemon-sim.yaml has no '" << from << "' any more";
    return text;
  }
  return text.replace(at, from.size(), to);
}

// config/sim/daemon-sim.yaml with the wall-clock limits set for the VM: heartbeat consumers both
// ways `heartbeat_timeout_ms` (2 s where the row measures them, else 5 s; producers 100 ms), the
// inclinometer stale after 1 s, the drive's feedback (TPDO1) after 1.5 s, the buttons after 2 s.
// With five builds sharing the host's two cores the whole TCG VM was seen to stall for over a
// second (heartbeats lost both ways at once, then recovered), which tripped 1 s consumers, and once
// for over 2 s; overruns never fault (as in test_vcan_daemon.cpp), MPC plans may be up to 100
// periods (2.4 s) late before the daemon calls them unusable. And the drive in CSV (mode velocity):
// the velocity loop then runs in the drive, i.e. in crane-sim's process, right at each physics
// step. With the daemon's PID closing the loop over the bus instead (CST), the VM's stalls of the
// daemon (up to 150 ms) delay its feedback by as much, and the loop was seen to overshoot to 2.5
// m/s with the force saturated at +-1000 N in the loaded VM: a test of the VM, not of the fault
// reactions. `safety_extra`: more safety keys. `extra_yaml`: more sections.
std::string daemon_config(const std::string& dir, const std::string& safety_extra,
                          const std::string& extra_yaml, int heartbeat_timeout_ms) {
  const std::string path = dir + "/daemon-vcan-faults.yaml";
  std::string text = read_file(source_dir() + "/config/sim/daemon-sim.yaml");
  text = replace_once(text, "master_heartbeat_timeout_ms: 250",
                      "master_heartbeat_timeout_ms: " + std::to_string(heartbeat_timeout_ms));
  text = replace_once(text, "master_heartbeat_ms: 100",
                      "master_heartbeat_ms: " + std::to_string(kMasterHeartbeatPeriodMs));
  text = std::regex_replace(text, std::regex(" heartbeat_timeout_ms: 250"),
                            " heartbeat_timeout_ms: " + std::to_string(heartbeat_timeout_ms));
  text = replace_once(text, "stale_after_s: 0.02",
                      "stale_after_s: " + std::to_string(kInclinometerStaleS));
  text = replace_once(text, "stale_after_s: 0.1", "stale_after_s: 2.0");
  text = replace_once(text, "  mode: torque", "  mode: velocity");
  std::ofstream(path) << daemon_yaml_at_cycle(text)
                      << "\nrt:\n  overrun_fault_count: 100000\n  overrun_window_s: 0.001\n"
                      << "  catch_up_late_ticks: false\n"
                      << "safety:\n  enable_timeout_s: 20.0\n  max_plan_age_periods: 100\n"
                      << "  drive_feedback_stale_s: " << kDriveFeedbackStaleS << "\n"
                      << safety_extra << extra_yaml
                      << (extra_yaml.find("controller:") == std::string::npos ? kMpcPidController
                                                                              : "");
  return path;
}

// One row of crane-sim's --trace.
struct SimRow {
  double t = 0, x = 0, v = 0, theta = 0, theta_dot = 0, force = 0;
  std::string state, trigger;
  int buttons = 0;
  // With a hoist (crane-sim's rope columns): the rope, its speed, the hoist's brake.
  double rope_m = 0, rope_speed_mps = 0;
  bool brake_closed = false;
  double sway_rad() const { return std::hypot(theta, theta_dot / kOmega); }
};

std::vector<SimRow> read_sim_trace(const std::string& path) {
  std::vector<SimRow> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) c.push_back(cell);
    if (c.size() != 9 && c.size() != 14) continue;
    SimRow r;
    r.t = std::stod(c[0]);
    r.x = std::stod(c[1]);
    r.v = std::stod(c[2]);
    r.theta = std::stod(c[3]);
    r.theta_dot = std::stod(c[4]);
    r.force = std::stod(c[5]);
    r.state = c[6];
    r.trigger = c[7];
    r.buttons = std::stoi(c[8]);
    if (c.size() == 14) {  // rope_length_m,rope_speed_mps,hoist_force_n,hoist_state,brake_closed
      r.rope_m = std::stod(c[9]);
      r.rope_speed_mps = std::stod(c[10]);
      r.brake_closed = c[13] == "1";
    }
    rows.push_back(r);
  }
  return rows;
}

// Index of the first row at or after t (rows.size() if none).
std::size_t row_at(const std::vector<SimRow>& rows, double t) {
  return static_cast<std::size_t>(
      std::lower_bound(rows.begin(), rows.end(), t,
                       [](const SimRow& r, double value) { return r.t < value - 1e-9; }) -
      rows.begin());
}

// The residual sway: the largest amplitude sqrt(theta^2 + (theta_dot/omega)^2) over the trace's
// last second (phase-independent; rope damping alone lets it decay by only ~1 %/s).
double residual_sway_rad(const std::vector<SimRow>& rows) {
  double worst = 0.0;
  for (std::size_t i = row_at(rows, rows.back().t - 1.0); i < rows.size(); ++i) {
    worst = std::max(worst, rows[i].sway_rad());
  }
  return worst;
}

unsigned le16(const std::string& hex, std::size_t byte) {
  return static_cast<unsigned>(std::stoul(hex.substr(2 * byte, 2), nullptr, 16) |
                               (std::stoul(hex.substr(2 * byte + 2, 2), nullptr, 16) << 8));
}

// The wall-clock time (us since the epoch, the candump clock) of a daemon log line's
// "HH:MM:SS.mmm" stamp (local time, same day as `reference_us`).
std::optional<std::uint64_t> log_line_time_us(const std::string& line, std::uint64_t reference_us) {
  int h = 0, m = 0, s = 0, ms = 0;
  if (std::sscanf(line.c_str(), "%d:%d:%d.%d", &h, &m, &s, &ms) != 4) return std::nullopt;
  const time_t ref = static_cast<time_t>(reference_us / 1'000'000u);
  tm local{};
  localtime_r(&ref, &local);
  local.tm_hour = h;
  local.tm_min = m;
  local.tm_sec = s;
  const time_t t = mktime(&local);
  if (t == static_cast<time_t>(-1)) return std::nullopt;
  return static_cast<std::uint64_t>(t) * 1'000'000u + static_cast<std::uint64_t>(ms) * 1000u;
}

// The first log line stamped at or after `after_us` (less 50 ms: log stamps were seen up to 34 ms
// before candump's receive stamp of the frame that caused them; the VM's two CPUs' clocks seem
// to disagree by that much) that contains one of
// `needles` (case-insensitive); its stamp. The stamp is when the logging thread wrote the line,
// after the RT loop queued the event: an upper bound of the event's time. (The lines' "t=" is
// the loop's own time, which leaves out the periods a late loop skips: it drifts from the wall
// clock in the VM and cannot be mapped onto candump's.)
std::optional<std::uint64_t> log_time_of(const std::string& log, std::uint64_t after_us,
                                         const std::vector<std::string>& needles) {
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    const std::string l = lower(line);
    bool hit = false;
    for (const std::string& n : needles) hit = hit || l.find(lower(n)) != std::string::npos;
    if (!hit) continue;
    const auto t = log_line_time_us(line, after_us);
    if (t && *t + 50'000 >= after_us) return std::max(*t, after_us);
  }
  return std::nullopt;
}

// Stop distance limit when the drive, which no new RPDO reaches, holds its last target velocity
// (CSV) until its own consumer of the master heartbeat (0x1016) faults it, then coasts. The
// daemon never asks for more than limits.cart_velocity_max_mps (1.2 m/s); the drive's velocity
// loop (damping 0.8) overshoots a step by 1.5 %: at most 1.25 m/s, for at most the consumer time
// (2 s of wall clock, so at most 2 s of crane time, see the file comment) plus the VM's slack
// for crane-sim's own late wake-ups (vm_slack_s), then coasting from there.
double held_velocity_stop_limit_m(double v0_mps, double slack_s) {
  const double t_s = kMasterHeartbeatTimeoutMs / 1000.0 + slack_s;
  const double v_hold = std::max(v0_mps, 1.25);
  return v_hold * t_s + v_hold * v_hold / (2 * kCoastDecelMinMps2) + kSwayPositionSlackM;
}

std::string fmt_or_dash(std::optional<double> v, const char* format) {
  if (!v) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, *v);
  return buf;
}

void print_fault_row(const std::string& row, std::optional<double> reaction_ms,
                     std::optional<double> stop_m, std::optional<double> sway_deg) {
  std::printf("FAULT-ROW %s: reaction %s ms, stop distance %s m, residual sway %s deg\n",
              row.c_str(), fmt_or_dash(reaction_ms, "%.0f").c_str(),
              fmt_or_dash(stop_m, "%.3f").c_str(), fmt_or_dash(sway_deg, "%.2f").c_str());
  std::fflush(stdout);
}

class VcanFaults : public ::testing::Test {
 protected:
  // candump, then crane-sim (it boots its nodes and waits for SYNCs), then the daemon.
  // `extra_yaml`: more top-level sections of the daemon's configuration.
  void start(const std::string& name, const std::string& scenario,
             const std::string& safety_extra = "", bool free_run = false,
             const std::string& extra_yaml = "", int heartbeat_timeout_ms = 5000) {
    dir_ = work_dir("faults_" + name);
    // The processes write into tmpfs, copied into the work directory at the end: in the VM the
    // build tree is the host's over 9p, where every line is a round trip through QEMU; candump
    // writing its thousands of lines per second there fell seconds behind the bus (its end
    // marker never came), and the daemon's log stamps lagged by as much.
    run_dir_ = "/dev/shm/antisway-vcan-faults-" + std::to_string(getpid()) + "-" + name;
    std::filesystem::remove_all(run_dir_);
    std::filesystem::create_directories(run_dir_);
    sim_log_ = run_dir_ + "/crane-sim.log";
    daemon_log_ = run_dir_ + "/antiswayd.log";
    trace_path_ = run_dir_ + "/plant-trace.csv";
    dump_ = std::make_unique<Candump>(run_dir_ + "/candump.log");
    dump_->start();
    const std::string sim_scenario = run_dir_ + "/crane-sim-at-cycle.yaml";
    std::ofstream(sim_scenario) << sim_yaml_at_cycle(read_file(scenario_path(scenario)));
    std::vector<std::string> sim_argv = {crane_sim_path(), "--interface", interface_name(),
                                         "--scenario",     sim_scenario,  "--lockstep",
                                         "--trace",        trace_path_};
    if (free_run) {
      sim_argv.push_back("--free-run-after-ms");
      sim_argv.push_back("200");
    }
    sim_ = Process(sim_argv, sim_log_);
    ASSERT_TRUE(
        wait_until([&] { return read_file(sim_log_).find(" on ") != std::string::npos; }, 60'000))
        << read_file(sim_log_);
    daemon_ = Process({antiswayd_path(), "--config",
                       daemon_config(dir_, safety_extra, extra_yaml, heartbeat_timeout_ms),
                       "--control-socket", socket_path()},
                      daemon_log_);
  }

  void TearDown() override {
    sim_.terminate(10'000);
    daemon_.terminate(30'000);
    if (dump_) dump_->stop();  // no-op if finish() stopped it
    ::unlink(socket_path().c_str());
    if (!run_dir_.empty()) {
      std::error_code ec;
      for (const auto& f : std::filesystem::directory_iterator(run_dir_, ec)) {
        std::filesystem::copy_file(f.path(), dir_ + "/" + f.path().filename().string(),
                                   std::filesystem::copy_options::overwrite_existing, ec);
      }
      std::filesystem::remove_all(run_dir_, ec);
    }
  }

  std::optional<std::string> status_json() {
    try {
      std::string reply =
          ctl::control_request(socket_path(), "status", std::chrono::milliseconds(3000));
      if (ctl::is_error_reply(reply)) return std::nullopt;
      return reply;
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }
  std::optional<ctl::DaemonStatus> status() {
    const auto json = status_json();
    if (!json) return std::nullopt;
    try {
      return ctl::parse_status_json(*json);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "status reply does not parse: " << e.what() << "\n" << *json;
      return std::nullopt;
    }
  }
  std::string state() {
    const auto s = status();
    return s ? std::string(s->supervisor_state.view()) : std::string("?");
  }
  // Waits until the loop has run `ticks` ticks (= SYNCs = crane-time cycles: ticks_for()).
  bool wait_ticks(std::uint64_t ticks, int timeout_ms = 180'000) {
    return wait_until(
        [&] {
          const auto s = status();
          return s && s->loop.ticks >= ticks;
        },
        timeout_ms);
  }
  std::uint64_t ticks() {
    const auto s = status();
    return s ? s->loop.ticks : 0;
  }
  bool wait_log(const std::string& needle, int timeout_ms) {
    return wait_until(
        [&] { return lower(read_file(daemon_log_)).find(lower(needle)) != std::string::npos; },
        timeout_ms);
  }

  // Ready, then the forward button pressed (the I/O module reports it at the next SYNC).
  void press_forward() {
    ASSERT_TRUE(wait_until(
        [&] {
          const auto s = status();
          return s && s->supervisor_state.view() == "ready" && s->loop.ticks >= ticks_for(0.3);
        },
        180'000))
        << "never ready: " << read_file(daemon_log_);
    ASSERT_EQ(cansend("203#01"), 0);
    ASSERT_TRUE(wait_until([&] { return state() == "operating"; }, 60'000))
        << "the daemon did not take the button (state " << state()
        << "): " << read_file(daemon_log_);
  }
  void release() { ASSERT_EQ(cansend("203#00"), 0); }

  // Ends crane-sim first, so that the trace ends where the test's observation ends (the daemon's
  // exit afterwards does not move the plant), then the daemon and candump.
  void finish() {
    EXPECT_EQ(sim_.terminate(30'000), 0) << read_file(sim_log_);
    daemon_.terminate(60'000);
    dump_->stop();
    trace_ = read_sim_trace(trace_path_);
    frames_ = dump_->lines();
    log_ = read_file(daemon_log_);
    slack_s_ = vm_slack_s(run_max_wakeup_s(log_));
    std::printf("  cycle %.0f ms, VM slack %.3f s (from the measured wake-up latency)\n",
                cycle_s() * 1e3, slack_s_);
    ASSERT_GT(trace_.size(), ticks_for(1.0)) << "no trace in " << trace_path_;
  }

  // The first row with the forward button pressed; asserts it came early enough for the cart to
  // cruise at about 1 m/s before the fault.
  std::size_t press_row() {
    for (std::size_t i = 0; i < trace_.size(); ++i) {
      if (trace_[i].buttons & 1) return i;
    }
    ADD_FAILURE() << "the button press never reached the I/O module";
    return 0;
  }
  std::size_t release_row(std::size_t after) {
    for (std::size_t i = after; i < trace_.size(); ++i) {
      if (!(trace_[i].buttons & 1)) return i;
    }
    ADD_FAILURE() << "the button release never reached the I/O module";
    return trace_.size() - 1;
  }
  void expect_cruising_at(std::size_t row) {
    const std::size_t press = press_row();
    EXPECT_LE(trace_[press].t, kFaultAtS - 2.0) << "pressed too late to cruise before the fault";
    ASSERT_LT(row, trace_.size());
    // About 1 m/s: the mpc-pid cruise wobbles by up to 0.25 m/s in the loaded VM, where MPC plans
    // come late (the drive rows' zv-pid cruise holds 1.000 m/s).
    EXPECT_GT(trace_[row].v, 0.6) << "not cruising at t=" << trace_[row].t;
    EXPECT_LT(trace_[row].v, 1.3);
  }

  // candump frames after `after_us`.
  const DumpLine* first_frame(std::uint64_t after_us,
                              const std::function<bool(const DumpLine&)>& match) const {
    for (const DumpLine& d : frames_) {
      if (d.time_us > after_us && match(d)) return &d;
    }
    return nullptr;
  }
  const DumpLine* last_frame(const std::function<bool(const DumpLine&)>& match,
                             std::uint64_t before_us = UINT64_MAX) const {
    const DumpLine* found = nullptr;
    for (const DumpLine& d : frames_) {
      if (d.time_us < before_us && match(d)) found = &d;
    }
    return found;
  }
  // The daemon's first reaction on the bus after `injection_us`: a controlword on 0x201 other
  // than the last one before, or any NMT command.
  const DumpLine* bus_reaction(std::uint64_t injection_us) const {
    const DumpLine* before =
        last_frame([](const DumpLine& d) { return d.id == "201"; }, injection_us);
    const unsigned cw_before = before ? le16(before->data, 0) : 0xFFFFu;
    return first_frame(injection_us, [&](const DumpLine& d) {
      return d.id == "000" || (d.id == "201" && d.data.size() >= 4 && le16(d.data, 0) != cw_before);
    });
  }
  // Reaction time: the bus reaction, or else the first log line after the injection that has one
  // of `needles`.
  std::optional<double> reaction_ms(std::uint64_t injection_us,
                                    const std::vector<std::string>& needles, bool bus = true) {
    std::optional<std::uint64_t> at;
    if (bus) {
      if (const DumpLine* r = bus_reaction(injection_us)) at = r->time_us;
    }
    if (!at) at = log_time_of(log_, injection_us, needles);
    if (!at) return std::nullopt;
    return (static_cast<double>(*at) - static_cast<double>(injection_us)) / 1000.0;
  }

  std::string dump_path() const { return dir_ + "/candump.log"; }

  std::string dir_, run_dir_, sim_log_, daemon_log_, trace_path_, log_;
  double slack_s_ = 0.0;  // vm_slack_s of this run, set by finish()
  std::unique_ptr<Candump> dump_;
  Process sim_, daemon_;
  std::vector<SimRow> trace_;
  std::vector<DumpLine> frames_;
};

// 1. The drive's cable is cut while cruising: the daemon faults on the missing TPDO1 ("drive
// feedback lost", safety.drive_feedback_stale_s) before its heartbeat consumer reports the timeout,
// and the drive, hearing no master heartbeat either, stops by itself.
TEST_F(VcanFaults, DriveHeartbeatLostFaultsAndTheDriveStopsByItself) {
  ASSERT_NO_FATAL_FAILURE(start("drive_disconnected", "drive-disconnected", "", /*free_run=*/true,
                                kZvPidController, kDriveHeartbeatTimeoutMs));
  ASSERT_NO_FATAL_FAILURE(press_forward());
  ASSERT_TRUE(wait_log("drive feedback lost", 240'000)) << read_file(daemon_log_);
  const auto s = status();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->supervisor_state.view(), "fault");
  const auto json = status_json();
  EXPECT_TRUE(json && json->find("drive feedback lost") != std::string::npos)
      << json.value_or("no status");
  // The heartbeat consumer still reports the drive's silence, later.
  EXPECT_TRUE(wait_log("heartbeat of node 1: heartbeat timeout", 60'000)) << read_file(daemon_log_);
  // 3 s of crane time for the coasting cart to come to rest and a second of sway to measure;
  // without SYNCs (a daemon that stopped its loop) the plant runs free: wait on the wall clock.
  const std::uint64_t t = ticks();
  wait_ticks(t + ticks_for(3.0), 60'000);
  sleep_ms(1000);
  ASSERT_NO_FATAL_FAILURE(finish());

  // Injection: the drive's last frame on the bus (TPDO1 0x181, TPDO2 0x281, heartbeat 0x701).
  const DumpLine* last_drive =
      last_frame([](const DumpLine& d) { return d.id == "181" || d.id == "281" || d.id == "701"; });
  ASSERT_NE(last_drive, nullptr);
  const std::optional<double> reaction = reaction_ms(last_drive->time_us, {"drive feedback lost"});
  // Nothing from the drive after the cut, not even its EMCY 0x8130: it is lost on the cable.
  EXPECT_EQ(first_frame(last_drive->time_us, [](const DumpLine& d) { return d.id == "081"; }),
            nullptr);

  const std::size_t inject = row_at(trace_, kFaultAtS);
  expect_cruising_at(inject);
  // The drive left Operation enabled by itself (the daemon's commands no longer reach it).
  std::size_t drive_stop = trace_.size();
  for (std::size_t i = inject; i < trace_.size(); ++i) {
    if (trace_[i].state != "Operation enabled") {
      drive_stop = i;
      break;
    }
  }
  ASSERT_LT(drive_stop, trace_.size()) << "the drive never left Operation enabled";
  EXPECT_EQ(trace_[drive_stop].state, "Fault");
  const SimRow& end = trace_.back();
  EXPECT_LT(std::abs(end.v), 0.01) << "the cart has not stopped";
  const double v0 = trace_[inject].v;
  const double stop_m = end.x - trace_[inject].x;
  const double limit_m = held_velocity_stop_limit_m(v0, slack_s_);
  print_fault_row("drive heartbeat lost (vcan)", reaction, stop_m,
                  residual_sway_rad(trace_) * kRadToDeg);
  std::printf(
      "  cut at t=%.3f s at %.3f m/s; the drive faulted by itself %.3f s (crane time) later\n",
      trace_[inject].t, v0, trace_[drive_stop].t - trace_[inject].t);
  EXPECT_LE(trace_[drive_stop].t - trace_[inject].t, kMasterHeartbeatTimeoutMs / 1000.0 + slack_s_);
  EXPECT_LT(stop_m, limit_m);
  ASSERT_TRUE(reaction);
  // The fault comes once the last TPDO1 (within a period of the drive's last frame) is older than
  // drive_feedback_stale_s and as many SYNCs went out; margin for the VM's late wake-ups: the
  // slack derived from the latency this run measured.
  EXPECT_GE(*reaction, 1000.0 * kDriveFeedbackStaleS - 20.0);
  EXPECT_LE(*reaction, 1000.0 * kDriveFeedbackStaleS + 1000.0 * slack_s_);
}

// 4. SIGKILL of the daemon while cruising: no controlled stop is possible; the drive's consumer of
// the master heartbeat (0x1016 as commissioned: 1 s) faults it (EMCY 0x8130) and the cart coasts.
TEST_F(VcanFaults, SigkillOfTheDaemonTheDriveStopsOnTheLostMasterHeartbeat) {
  ASSERT_NO_FATAL_FAILURE(start("sigkill", "no-fault", "", /*free_run=*/true, kZvPidController,
                                kMasterHeartbeatTimeoutMs));
  ASSERT_NO_FATAL_FAILURE(press_forward());
  ASSERT_TRUE(wait_ticks(ticks_for(4.0))) << read_file(daemon_log_);
  daemon_.signal(SIGKILL);
  EXPECT_EQ(daemon_.wait(10'000), 128 + SIGKILL);
  // The EMCY 0x8130 from the drive: "3081" (code, little endian), register 0x11.
  ASSERT_TRUE(wait_until(
      [&] {
        for (const DumpLine& d : dump_->lines()) {
          if (d.id == "081" && d.data.rfind("3081", 0) == 0) return true;
        }
        return false;
      },
      60'000))
      << read_file(sim_log_);
  sleep_ms(3000);  // the coasting cart (free-running physics) comes to rest
  ASSERT_NO_FATAL_FAILURE(finish());

  // Injection: the daemon's last frame (SYNC 0x080, RPDO1 0x201, heartbeat 0x77F, NMT 0x000).
  const DumpLine* last_master = last_frame([](const DumpLine& d) {
    return d.id == "080" || d.id == "201" || d.id == "77F" || d.id == "000";
  });
  ASSERT_NE(last_master, nullptr);
  const DumpLine* emcy = first_frame(last_master->time_us, [](const DumpLine& d) {
    return d.id == "081" && d.data.rfind("3081", 0) == 0;
  });
  ASSERT_NE(emcy, nullptr);
  EXPECT_EQ(emcy->data, "3081110000000000");  // error register: generic | communication
  const double reaction = static_cast<double>(emcy->time_us - last_master->time_us) / 1000.0;

  // The kill in crane time: the last step a SYNC drove.
  std::size_t kill = 0;
  for (std::size_t i = 0; i < trace_.size(); ++i) {
    if (trace_[i].trigger == "sync") kill = i;
  }
  ASSERT_GT(kill, 0u);
  expect_cruising_at(kill);
  std::size_t drive_stop = trace_.size();
  for (std::size_t i = kill; i < trace_.size(); ++i) {
    if (trace_[i].state != "Operation enabled") {
      drive_stop = i;
      break;
    }
  }
  ASSERT_LT(drive_stop, trace_.size());
  EXPECT_EQ(trace_[drive_stop].state, "Fault");
  EXPECT_EQ(trace_[drive_stop].trigger, "free-run");
  const SimRow& end = trace_.back();
  EXPECT_LT(std::abs(end.v), 0.01);
  const double v0 = trace_[kill].v;
  const double stop_m = end.x - trace_[kill].x;
  const double limit_m = held_velocity_stop_limit_m(v0, slack_s_);
  print_fault_row("SIGKILL of antiswayd (vcan)", reaction, stop_m,
                  residual_sway_rad(trace_) * kRadToDeg);
  std::printf("  killed at t=%.3f s at %.3f m/s; the drive faulted %.3f s (crane time) later\n",
              trace_[kill].t, v0, trace_[drive_stop].t - trace_[kill].t);
  EXPECT_LT(stop_m, limit_m);
  // The consumer counts from the last heartbeat, at most one period (+ late wake-ups) before the
  // kill; margin for the VM: the slack from the measured latency (crane-sim's own wake-ups).
  EXPECT_GE(reaction, kMasterHeartbeatTimeoutMs - kMasterHeartbeatPeriodMs - 300);
  EXPECT_LE(reaction, kMasterHeartbeatTimeoutMs + 1000.0 * slack_s_);
}

// 2. The drive reports EMCY 0x2310 and enters CiA 402 Fault (crane-sim: fault reaction "disable
// drive", the cart coasts): the daemon faults, logs code and text, `antiswayctl status` shows
// the fault, which stays latched until `antiswayctl fault-reset`: then the daemon sends the
// CiA 402 fault-reset edge (controlword bit 7), enables the drive again and is ready.
TEST_F(VcanFaults, DriveEmcyFaultsLatchedUntilOperatorFaultReset) {
  ASSERT_NO_FATAL_FAILURE(start("drive_emcy", "drive-emcy", "", false, kZvPidController));
  ASSERT_NO_FATAL_FAILURE(press_forward());
  ASSERT_TRUE(wait_until([&] { return state() == "fault"; }, 240'000)) << read_file(daemon_log_);
  const std::uint64_t fault_ticks = ticks();
  // Latched: 3 s of crane time later (the cart has coasted to rest) still in fault.
  ASSERT_TRUE(wait_ticks(fault_ticks + ticks_for(3.0), 120'000));
  EXPECT_EQ(state(), "fault");
  const std::string ctl_log = dir_ + "/antiswayctl-status.txt";
  EXPECT_EQ(run({antiswayctl_path(), "--socket", socket_path(), "status"}, ctl_log), 0);
  const std::string ctl_status = read_file(ctl_log);
  EXPECT_NE(lower(ctl_status).find("fault"), std::string::npos) << ctl_status;
  const auto json = status_json();
  ASSERT_TRUE(json);
  const std::string emcy_log = read_file(daemon_log_);
  // The code and its text (CiA 402: 0x2310 continuous over current) in the log.
  EXPECT_NE(emcy_log.find("0x2310 (continuous over current)"), std::string::npos) << emcy_log;

  // The operator lets go of the button first: a reset with the button held would drive on at once.
  ASSERT_NO_FATAL_FAILURE(release());
  ASSERT_TRUE(wait_ticks(ticks() + ticks_for(0.2), 60'000));
  EXPECT_EQ(state(), "fault");
  const std::string reset_log = dir_ + "/antiswayctl-fault-reset.txt";
  const int reset_status =
      run({antiswayctl_path(), "--socket", socket_path(), "fault-reset"}, reset_log);
  EXPECT_EQ(reset_status, 0) << read_file(reset_log);
  const bool ready = wait_until([&] { return state() == "ready"; }, 30'000);
  const std::uint64_t ready_ticks = ticks();
  if (ready)
    wait_ticks(ready_ticks + ticks_for(0.5), 60'000);  // the re-enabled drive holds the cart
  ASSERT_NO_FATAL_FAILURE(finish());

  const DumpLine* emcy = first_frame(0, [](const DumpLine& d) { return d.id == "081"; });
  ASSERT_NE(emcy, nullptr) << "no EMCY in " << dump_path();
  // EMCY: code 0x2310 little endian, error register generic | current = 0x03.
  EXPECT_EQ(emcy->data, "1023030000000000");
  const std::optional<double> reaction = reaction_ms(emcy->time_us, {"EMCY from the drive"});

  const std::size_t inject = row_at(trace_, kFaultAtS);
  expect_cruising_at(inject);
  // The cart coasts to rest; the stop ends where the drive leaves Fault (the operator's reset),
  // or where the trace ends.
  std::size_t fault_row = inject;
  while (fault_row + 1 < trace_.size() && trace_[fault_row].state != "Fault") ++fault_row;
  EXPECT_LE(trace_[fault_row].t, kFaultAtS + 2.0 * cycle_s());  // the drive faulted at once
  std::size_t stop = fault_row;
  while (stop + 1 < trace_.size() && trace_[stop + 1].state == "Fault") ++stop;
  EXPECT_LT(std::abs(trace_[stop].v), 0.01);
  const double v0 = trace_[inject].v;
  const double stop_m = trace_[stop].x - trace_[inject].x;
  // Coasting from the instant of the fault (no reaction delay: the drive disables itself).
  const double limit_m = v0 * v0 / (2 * kCoastDecelMinMps2) + kSwayPositionSlackM;
  print_fault_row("drive EMCY 0x2310 / CiA 402 fault (vcan)", reaction, stop_m,
                  trace_[stop].sway_rad() * kRadToDeg);
  EXPECT_LT(stop_m, limit_m);
  ASSERT_TRUE(reaction);
  EXPECT_LE(*reaction, 1000.0 * slack_s_);  // the EMCY is handled on the next tick; VM slack

  // The operator's fault reset, after the EMCY only: the CiA 402 fault-reset edge (controlword
  // bit 7) on 0x201, then the drive in Operation enabled again (statusword & 0x6F == 0x27 on
  // 0x181) and the daemon ready.
  const DumpLine* reset_edge = first_frame(emcy->time_us, [](const DumpLine& d) {
    return d.id == "201" && (le16(d.data, 0) & 0x0080u) != 0;
  });
  ASSERT_NE(reset_edge, nullptr) << "no fault-reset edge on 0x201 after the EMCY";
  EXPECT_NE(first_frame(reset_edge->time_us,
                        [](const DumpLine& d) {
                          return d.id == "181" && (le16(d.data, 0) & 0x006Fu) == 0x0027u;
                        }),
            nullptr)
      << "the drive never showed Operation enabled after the reset";
  EXPECT_TRUE(ready) << "not ready after antiswayctl fault-reset: " << log_;
  EXPECT_EQ(trace_.back().state, "Operation enabled");
}

// The hoist (issue 15) at crane-sim's defaults (node 4, its VM-relaxed consumers as the drive's),
// soft limits inside crane-sim's end stops (0.5 and 5 m).
constexpr const char* kHoistSection =
    "hoist:\n  heartbeat_timeout_ms: 5000\n  master_heartbeat_timeout_ms: 5000\n"
    "  rope_length_min_m: 0.8\n  rope_length_max_m: 4.5\n";

// The hoist rows while the cart cruises at 1 m/s, end to end: crane-sim's node 4 goes wrong at
// 4 s. The daemon brings the travel to its controlled stop with the row's reason in its log, then
// faults; the hoist's brake holds the rope where it was (the test presses no hoist button).
class VcanHoistFaults : public VcanFaults {
 protected:
  // Runs `scenario` with the cart pressed forward until the daemon faults; its log must give
  // `reason`.
  void run_hoist_case(const char* name, const char* scenario, const char* reason) {
    ASSERT_NO_FATAL_FAILURE(
        start(name, scenario, "", false, std::string(kZvPidController) + kHoistSection));
    ASSERT_NO_FATAL_FAILURE(press_forward());
    ASSERT_TRUE(wait_until([&] { return state() == "fault"; }, 240'000)) << read_file(daemon_log_);
    ASSERT_TRUE(wait_ticks(ticks() + ticks_for(1.0), 120'000));
    EXPECT_EQ(state(), "fault");
    const auto json = status_json();
    ASSERT_TRUE(json);
    EXPECT_NE(json->find(R"("hoist":{"present":true,"state":"fault")"), std::string::npos) << *json;
    ASSERT_NO_FATAL_FAILURE(release());
    ASSERT_NO_FATAL_FAILURE(finish());
    EXPECT_NE(log_.find(reason), std::string::npos) << reason << "\n" << log_;
  }

  // The controlled stop from the injection: the cart comes to rest, the brake holds the rope.
  // detect_s: how long the row takes to see the fault by design (a stale time; 0: at once).
  void expect_stop_and_brake(const char* row, std::optional<double> reaction,
                             double detect_s = 0.0) {
    const std::size_t inject = row_at(trace_, kFaultAtS);
    expect_cruising_at(inject);
    ASSERT_GT(trace_[inject].rope_m, 0.0) << "no rope columns in crane-sim's trace";
    std::size_t stop = inject;
    while (stop + 1 < trace_.size() && std::abs(trace_[stop].v) >= 0.01) ++stop;
    ASSERT_LT(stop + 1, trace_.size()) << "the cart never came to rest";
    const double stop_m = trace_[stop].x - trace_[inject].x;
    const double v0 = trace_[inject].v;
    print_fault_row(row, reaction, stop_m, residual_sway_rad(trace_) * kRadToDeg);
    // No faster than the drive's profile deceleration allows, no longer than cruising until the
    // fault is seen, then the fallback's ramp (v0^2 / 2a at 0.5 m/s^2) and its sway-free tail.
    EXPECT_GT(stop_m, 0.0);
    EXPECT_LT(stop_m, v0 * (detect_s + slack_s_) + v0 * v0 / (2.0 * 0.5) + v0 * kHalfPeriodS +
                          kSwayPositionSlackM);
    EXPECT_TRUE(trace_.back().brake_closed);
    EXPECT_NEAR(trace_.back().rope_m, trace_[inject].rope_m, 0.01) << "the brake holds the rope";
    ASSERT_TRUE(reaction);
    if (detect_s > 0.0) {
      EXPECT_GE(*reaction, 1000.0 * detect_s - 20.0);
    }
    EXPECT_LE(*reaction, 1000.0 * (detect_s + slack_s_));
  }
};

constexpr const char* kHoistTpdo1 = "184";
constexpr const char* kHoistTpdo2 = "284";

// The hoist drive's EMCY: crane-sim's node 4 reports EMCY 0x2310 at 4 s and enters Fault (its
// brake closes, config/sim/faults/hoist-emcy.yaml): "EMCY from the hoist drive".
TEST_F(VcanHoistFaults, HoistEmcyStopsTheTravelThenFaultsAndTheBrakeHolds) {
  ASSERT_NO_FATAL_FAILURE(run_hoist_case("hoist_emcy", "hoist-emcy", "EMCY from the hoist drive"));
  const DumpLine* emcy = first_frame(0, [](const DumpLine& d) { return d.id == "084"; });
  ASSERT_NE(emcy, nullptr) << "no EMCY from node 4 in " << dump_path();
  EXPECT_EQ(emcy->data.substr(0, 4), "1023") << "0x2310, little endian";
  expect_stop_and_brake("hoist drive EMCY 0x2310 while travelling (vcan)",
                        reaction_ms(emcy->time_us, {"EMCY from the hoist drive"}, /*bus=*/false));
}

// The hoist drive lost: node 4's transmitter dies at 4 s (config/sim/faults/hoist-silent.yaml).
// Its TPDOs stop; after the stale time (safety.drive_feedback_stale_s, 1.5 s in this VM
// configuration, and as many SYNCs; the daemon's default 20 ms) the daemon reports the
// feedback lost, sends disable voltage at once (a drive not heard gets no quick stop to wait for)
// and brings the travel to its controlled stop. The drive still receives: its brake closes.
TEST_F(VcanHoistFaults, SilentHoistStopsTheTravelThenFaultsAndTheBrakeHolds) {
  ASSERT_NO_FATAL_FAILURE(run_hoist_case("hoist_silent", "hoist-silent", "hoist feedback lost"));
  const DumpLine* last = last_frame([](const DumpLine& d) {
    return d.id == kHoistTpdo1 || d.id == kHoistTpdo2 || d.id == "704";
  });
  ASSERT_NE(last, nullptr) << "no frame from node 4 in " << dump_path();
  EXPECT_EQ(first_frame(last->time_us, [](const DumpLine& d) { return d.id == "084"; }), nullptr)
      << "a silent node sends no EMCY";
  // The daemon's disable voltage to the hoist (controlword 0x0000 in its RPDO1 0x204) after it.
  EXPECT_NE(first_frame(last->time_us,
                        [](const DumpLine& d) {
                          return d.id == "204" && d.data.size() >= 4 && le16(d.data, 0) == 0;
                        }),
            nullptr)
      << "no disable voltage to the hoist in " << dump_path();
  expect_stop_and_brake("hoist drive silent while travelling (vcan)",
                        reaction_ms(last->time_us, {"hoist feedback lost"}, /*bus=*/false),
                        kDriveFeedbackStaleS);
}

// The rope length implausible: from 4 s node 4's position actual value reports 9 m of rope while
// the hook hangs at 1.5 m (config/sim/faults/hoist-rope-implausible.yaml), beyond the soft limit
// 4.5 m + hoist.rope_length_margin_m and a jump no hoist speed allows. The daemon keeps the last
// plausible rope for the travel's controlled stop and faults.
TEST_F(VcanHoistFaults, ImplausibleRopeStopsTheTravelThenFaults) {
  ASSERT_NO_FATAL_FAILURE(
      run_hoist_case("hoist_rope", "hoist-rope-implausible", "rope length implausible"));
  // TPDO2: position actual i32 (increments; 0 at the reference 1.5 m, 130 380 per metre with
  // crane-sim's drum), then torque actual. The first frame more than a metre off is the injection.
  const DumpLine* wrong = first_frame(0, [](const DumpLine& d) {
    if (d.id != kHoistTpdo2 || d.data.size() < 8) return false;
    const auto position = static_cast<std::int32_t>(le16(d.data, 0) | (le16(d.data, 2) << 16));
    return position > 130'380;
  });
  ASSERT_NE(wrong, nullptr) << "no TPDO2 with the wrong rope in " << dump_path();
  expect_stop_and_brake("hoist rope length implausible while travelling (vcan)",
                        reaction_ms(wrong->time_us, {"rope length implausible"}, /*bus=*/false));
}

// 3. Inclinometer faults. Default (safety.on_inclinometer_fault: zv_open_loop): the operator
// keeps driving on the ZV-shaped open-loop reference, the daemon says "degraded" in its log and
// status; after the release the cart stops on the ZV-shaped ramp. controlled_stop: the daemon
// stops the cart by itself and disables the drive.
struct InclinometerCase {
  const char* row;
  const char* scenario;
  bool controlled_stop;
  // The release: this long (crane time) after the fault; < 0: the scenario's button timeline
  // presses and releases (inclinometer-frozen.yaml: a frozen reading is detected only while the
  // cart's velocity changes, daemon/core/inclinometer_watch.hpp, so the release follows the
  // freeze by 0.3 s, at a repeatable instant).
  double release_after_s;
  const char* cause;  // what the daemon's log must name as the reason
};

class VcanInclinometerFaults : public VcanFaults {
 protected:
  void run_case(const InclinometerCase& c) {
    ASSERT_NO_FATAL_FAILURE(
        start(std::string("inclinometer_") + c.scenario + (c.controlled_stop ? "_stop" : "_zv"),
              c.scenario, c.controlled_stop ? "  on_inclinometer_fault: controlled_stop\n" : ""));
    const bool timeline = c.release_after_s < 0;
    std::uint64_t release_ticks = 0;
    std::string json_before_release;
    if (timeline) {
      ASSERT_TRUE(wait_until([&] { return state() == "operating"; }, 180'000))
          << "the daemon did not take the timeline's button: " << read_file(daemon_log_);
      release_ticks = ticks_for(kFaultAtS + 0.3);
      // Degraded once the deceleration shows the frozen value: the status then says so.
      ASSERT_TRUE(wait_ticks(release_ticks + ticks_for(1.0))) << read_file(daemon_log_);
      json_before_release = status_json().value_or("");
    } else {
      ASSERT_NO_FATAL_FAILURE(press_forward());
      release_ticks = ticks_for(kFaultAtS + c.release_after_s);
      ASSERT_TRUE(wait_ticks(release_ticks)) << read_file(daemon_log_);
      json_before_release = status_json().value_or("");
      ASSERT_NO_FATAL_FAILURE(release());
    }
    // The stop (ZV-shaped: ramp + half a sway period, about 2 s) and a second to measure the sway.
    ASSERT_TRUE(wait_ticks(release_ticks + ticks_for(5.0))) << read_file(daemon_log_);
    if (c.controlled_stop) {
      // The drive is disabled once cart and sway are at rest (sway amplitude below
      // safety.at_rest_sway_deg, 2 deg, which rope damping alone may take long to reach), else
      // by the quick stop after safety.stop_max_duration_s (10 s of crane time).
      const std::uint64_t t = ticks();
      wait_until(
          [&] {
            const auto st = status();
            return st && (st->supervisor_state.view() == "stopped" ||
                          st->loop.ticks > t + ticks_for(12.0));
          },
          180'000);
    }
    const std::string json_end = status_json().value_or("");
    ASSERT_NO_FATAL_FAILURE(finish());

    const std::size_t inject = row_at(trace_, kFaultAtS);
    expect_cruising_at(inject);
    const std::size_t rel = release_row(press_row());
    const SimRow& end = trace_.back();
    EXPECT_LT(std::abs(end.v), 0.01) << "the cart has not stopped";
    const double v0 = trace_[inject].v;
    const double abrupt_rad = v0 * kOmega / kGravity;  // sway an instant stop would leave
    const double sway_rad = residual_sway_rad(trace_);

    // Injection on the bus: the inclinometer's last frame (silent), its first frame of the final
    // unchanged run (frozen), its first frame out of range (90 deg = 9000 = 0x2328).
    const std::string kind = c.scenario;
    const DumpLine* injection = nullptr;
    if (kind == "inclinometer-silent") {
      injection = last_frame([](const DumpLine& d) { return d.id == "182"; });
    } else if (kind == "inclinometer-frozen") {
      std::string last;
      for (const DumpLine& d : frames_) {
        if (d.id != "182") continue;
        if (d.data != last) injection = &d;
        last = d.data;
      }
    } else {
      injection =
          first_frame(0, [](const DumpLine& d) { return d.id == "182" && d.data == "2823"; });
    }
    ASSERT_NE(injection, nullptr);
    const std::vector<std::string> needles = c.controlled_stop
                                                 ? std::vector<std::string>{"operating -> stopping"}
                                                 : std::vector<std::string>{"degraded"};
    const std::optional<double> reaction = reaction_ms(injection->time_us, needles, false);
    // The first such reaction names this fault, not another one (e.g. a stall of the VM taken
    // for a silent sensor before the injection).
    {
      std::istringstream lines(log_);
      std::string first;
      for (std::string l; std::getline(lines, l);) {
        if (lower(l).find(needles[0]) != std::string::npos) {
          first = l;
          break;
        }
      }
      EXPECT_NE(first.find(c.cause), std::string::npos) << "first reaction: " << first;
    }

    double stop_m = 0.0;
    if (c.controlled_stop) {
      // The daemon stops the cart by itself, from the detection on (the release comes later).
      stop_m = end.x - trace_[inject].x;
      // Limit: detection within the staleness time (1 s, at most as long in crane time), a ramp
      // of at least 1 m/s^2 shaped against sway (ZV: + half a sway period), 0.3 m for the velocity
      // loop's lag and friction.
      const double limit_m = v0 * (kInclinometerStaleS + v0 / (2 * 1.0) + kHalfPeriodS) + 0.3;
      EXPECT_LT(stop_m, limit_m);
      EXPECT_NE(log_.find("operating -> stopping"), std::string::npos) << log_;
      // ... and the drive disabled at the end.
      EXPECT_NE(end.state, "Operation enabled");
      EXPECT_LT(trace_[rel].v, 0.9 * v0) << "no stop before the operator released the button";
    } else {
      // The operator kept driving after the fault, then stopped by releasing the button.
      EXPECT_GT(trace_[rel].v, 0.6) << "the cart did not keep operating after the fault";
      stop_m = end.x - trace_[rel].x;
      const double v_rel = trace_[rel].v;
      // Limit: the degraded reference ramps down at safety.degraded_acceleration_mps2 (1.5
      // m/s^2) through the ZV shaper (+ half a sway period); 0.3 m for the velocity loop's lag and
      // friction. A frozen reading is detected only 0.5 s into the deceleration.
      const double detect_s = kind == "inclinometer-frozen" ? 0.5 : 0.0;
      const double limit_m = v_rel * (detect_s + v_rel / (2 * 1.5) + kHalfPeriodS) + 0.3;
      EXPECT_LT(stop_m, limit_m);
      EXPECT_NE(lower(log_).find("degraded"), std::string::npos) << log_;
      EXPECT_NE(lower(json_before_release).find("degraded"), std::string::npos)
          << "status while degraded: " << json_before_release;
      EXPECT_EQ(end.state, "Operation enabled") << "degraded, not stopped: the drive stays on";
    }
    // Residual sway: an open-loop stop cannot see, so cannot remove, the sway there was when the
    // inclinometer failed (the amplitude over the 0.5 s before: 0.4-0.8 deg while cruising in the
    // loaded VM, where a cruise need not have settled yet); the ZV-shaped stop adds at most a
    // quarter of what an instant stop would (0.25 * v omega / g: 3.7 deg from 1 m/s). The frozen
    // reading misleads the sway feedback for the 0.5 s before its detection during the
    // deceleration, so there only: not worse than an instant stop.
    double sway_before_rad = 0.0;
    for (std::size_t i = row_at(trace_, kFaultAtS - 0.5); i <= inject; ++i) {
      sway_before_rad = std::max(sway_before_rad, trace_[i].sway_rad());
    }
    const double sway_limit =
        kind == "inclinometer-frozen" ? abrupt_rad : sway_before_rad + 0.25 * abrupt_rad;
    print_fault_row(c.row, reaction, stop_m, sway_rad * kRadToDeg);
    std::printf(
        "  fault at t=%.3f s at %.3f m/s (sway %.2f deg), release at t=%.3f s at %.3f m/s\n",
        trace_[inject].t, v0, sway_before_rad * kRadToDeg, trace_[rel].t, trace_[rel].v);
    std::printf("  status at the end: %s\n", json_end.c_str());
    EXPECT_LT(sway_rad, sway_limit);
    // The reaction never drives faster than limits.cart_velocity_max_mps (1.2 m/s), plus the
    // drive's velocity loop overshoot (1.5 %) and the cruise wobble seen before faults (0.05).
    double v_max = 0.0;
    for (std::size_t i = inject; i < trace_.size(); ++i) v_max = std::max(v_max, trace_[i].v);
    EXPECT_LT(v_max, 1.27) << "faster than the velocity limit after the fault";
    ASSERT_TRUE(reaction) << "no reaction in the log";
    // Staleness 1 s (silent), unchanged 0.2 s while decelerating (frozen), at once (range); VM
    // slack from the measured latency.
    EXPECT_LE(*reaction, kInclinometerStaleS * 1000 + 1000.0 * slack_s_);
  }
};

TEST_F(VcanInclinometerFaults, SilentDefaultDegradedZvOpenLoop) {
  // Released 2 s after the fault: the staleness (1 s of wall clock) is detected by then.
  run_case(
      {"inclinometer silent, zv_open_loop (vcan)", "inclinometer-silent", false, 2.0, "stale"});
}

TEST_F(VcanInclinometerFaults, FrozenDefaultDegradedZvOpenLoop) {
  run_case(
      {"inclinometer frozen, zv_open_loop (vcan)", "inclinometer-frozen", false, -1.0, "frozen"});
}

TEST_F(VcanInclinometerFaults, OutOfRangeDefaultDegradedZvOpenLoop) {
  run_case({"inclinometer out of range, zv_open_loop (vcan)", "inclinometer-out-of-range", false,
            1.5, "out of range"});
}

TEST_F(VcanInclinometerFaults, OutOfRangeControlledStop) {
  run_case({"inclinometer out of range, controlled_stop (vcan)", "inclinometer-out-of-range", true,
            1.5, "out of range"});
}

}  // namespace
}  // namespace antisway
