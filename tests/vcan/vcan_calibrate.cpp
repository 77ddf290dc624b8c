// vcan-calibrate: which control cycle does this machine (in the test VM: the emulated CPU)
// sustain for the whole daemon? Runs antiswayd against crane-sim in lockstep on vcan0, the crane
// at rest, for a few seconds of loop time at each of 1, 2, 5 and 10 ms (fastest first), and takes
// the first cycle that held: at most 0.5 % of ticks a period or more late, and a 99th-percentile
// wake-up latency of at most a quarter period (the loop then runs nearly every tick on the frames
// of the previous SYNC, the condition lockstep results need). The table also shows the MPC plans
// that came two or more ticks after their snapshot (the offline comparison assumes one): 2-18 %
// in the idle VM, which is not held against a cycle (the tests passed with them).
// candump records the bus meanwhile, as in the tests; the margins are for what the tests add (their
// status polls, crane-sim's trace). Writes the choice and the measured latencies as KEY=VALUE lines
// (--out FILE) for tools/vcan/run-calibrated.sh, and a table on stdout. When no cycle holds, the
// slowest is chosen and the table says so.
//
//   vcan-calibrate [--out FILE] [--seconds S] [--cycles-ms 1,2,5,10] (--help, --version)

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/app/run_command_line.hpp"
#include "tests/vcan/vcan_cycle.hpp"
#include "tests/vcan/vcan_harness.hpp"

namespace {

using namespace antisway::vcan_test;

struct Measurement {
  double cycle_s = 0.0;
  bool ran = false;
  std::uint64_t ticks = 0, overruns = 0;
  std::uint64_t plans = 0, late_plans = 0;
  double p99_s = 0.0, p999_s = 0.0, max_s = 0.0;
  std::string failure;
  bool held() const {
    return ran && ticks > 0 &&
           static_cast<double>(overruns) <= 0.005 * static_cast<double>(ticks) &&
           p99_s <= 0.25 * cycle_s;
  }
};

std::optional<double> us_field(const std::string& line, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(line, m, std::regex(" " + key + "=([0-9.]+)us"))) return std::nullopt;
  return std::stod(m[1].str()) * 1e-6;
}

Measurement measure(double cycle, double seconds, const std::string& work) {
  Measurement r;
  r.cycle_s = cycle;
  const std::string tag = std::to_string(std::llround(cycle * 1e3)) + "ms";
  const std::string dir = work + "/" + tag;
  std::filesystem::create_directories(dir);
  const std::string run_dir = "/dev/shm/antisway-vcan-calibrate-" + std::to_string(getpid());
  std::filesystem::create_directories(run_dir);

  // The crane at rest: no buttons, no push.
  std::string sim = read_file(source_dir() + "/config/sim/paper.yaml");
  sim =
      std::regex_replace(sim, std::regex("buttons:\\s*\\n\\s*- \\{[^}]*\\}[^\\n]*"), "buttons: []");
  sim = std::regex_replace(sim, std::regex("disturbances:\\s*\\n\\s*- \\{[^}]*\\}[^\\n]*"),
                           "disturbances: []");
  const std::string sim_path = dir + "/crane-sim.yaml";
  std::ofstream(sim_path) << sim_yaml_at_cycle(sim, cycle);
  // The wall-clock watchdogs relaxed as in the vcan daemon tests: this measures the loop, it
  // must not stop on a stall. Their scheme, the paper's MPC-PID.
  std::string daemon = read_file(source_dir() + "/config/sim/daemon-sim.yaml");
  daemon = std::regex_replace(daemon, std::regex("stale_after_s: [0-9.]+"), "stale_after_s: 2.0");
  daemon = std::regex_replace(daemon, std::regex("heartbeat_timeout_ms: [0-9]+"),
                              "heartbeat_timeout_ms: 5000");
  const std::string daemon_path = dir + "/antiswayd.yaml";
  std::ofstream(daemon_path) << daemon_yaml_at_cycle(daemon, cycle)
                             << "rt:\n  overrun_fault_count: 100000\n  overrun_window_s: 0.001\n"
                             << "  catch_up_late_ticks: false\n"
                             << "safety:\n  enable_timeout_s: 20.0\n"
                             << "  drive_feedback_stale_s: 5.0\n"
                             << "controller:\n  scheme: mpc-pid\n";

  const std::string sim_log = run_dir + "/crane-sim.log";
  const std::string daemon_log = run_dir + "/antiswayd.log";
  try {
    Process dump({"candump", "-L", interface_name()}, run_dir + "/candump.log");
    Process crane(
        {crane_sim_path(), "--interface", interface_name(), "--scenario", sim_path, "--lockstep"},
        sim_log);
    if (!wait_until([&] { return read_file(sim_log).find(" on ") != std::string::npos; }, 60'000)) {
      r.failure = "crane-sim did not start";
    } else {
      Process d({binary_dir() + "/daemon/antiswayd", "--config", daemon_path, "--control-socket",
                 run_dir + "/antiswayd.sock", "--duration", seconds_text(seconds)},
                daemon_log);
      const int status = d.wait(300'000);
      if (status != 0) r.failure = "antiswayd exited with status " + std::to_string(status);
    }
    crane.terminate(10'000);
  } catch (const std::exception& e) {
    r.failure = e.what();
  }
  const std::string log = read_file(daemon_log);
  std::filesystem::copy_file(daemon_log, dir + "/antiswayd.log",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(sim_log, dir + "/crane-sim.log",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::remove_all(run_dir);

  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    unsigned long long ticks = 0, overruns = 0;
    if (std::sscanf(line.c_str(), "loop: %llu ticks, %llu overruns", &ticks, &overruns) == 2) {
      r.ticks = ticks;
      r.overruns = overruns;
      r.ran = true;
    } else if (unsigned long long taken = 0, late = 0;
               std::sscanf(line.c_str(), "mpc plans: %llu taken, %llu late", &taken, &late) == 2) {
      r.plans = taken;
      r.late_plans = late;
    } else if (line.rfind("wake-up latency:", 0) == 0) {
      r.p99_s = us_field(line, "p99").value_or(1.0);
      r.p999_s = us_field(line, "p99.9").value_or(1.0);
      r.max_s = us_field(line, "max").value_or(1.0);
    }
  }
  if (!r.ran && r.failure.empty()) r.failure = "no loop statistics in " + dir + "/antiswayd.log";
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  double seconds = 3.0;
  std::vector<double> cycles_ms = {1, 2, 5, 10};
  CLI::App app{"vcan-calibrate: the control cycle this machine sustains for the daemon on vcan0",
               "vcan-calibrate"};
  app.set_version_flag("--version", std::string("vcan-calibrate ") + ANTISWAY_VERSION);
  app.add_option("--out", out, "write the choice as KEY=VALUE lines to this file");
  app.add_option("--seconds", seconds, "loop time per cycle, s (default 3)");
  app.add_option("--cycles-ms", cycles_ms, "cycles to try, fastest first (default 1,2,5,10)")
      ->delimiter(',');
  if (const auto code = antisway::app::parse_command_line(app, argc, argv)) return *code;
  if (!(seconds > 0.0)) {
    std::fprintf(stderr, "vcan-calibrate: --seconds must be positive\n");
    return 2;
  }
  std::vector<double> cycles;
  for (const double ms : cycles_ms) {
    if (!(ms > 0.0)) {
      std::fprintf(stderr, "vcan-calibrate: --cycles-ms needs positive milliseconds\n");
      return 2;
    }
    cycles.push_back(ms * 1e-3);
  }
  const std::string work = binary_dir() + "/tests/vcan/work/calibrate";
  std::filesystem::remove_all(work);
  std::filesystem::create_directories(work);

  std::printf("vcan-calibrate: antiswayd + crane-sim on %s, %.1f s of loop time per cycle\n",
              interface_name(), seconds);
  std::printf("  cycle    ticks  overruns  wake-up p99   p99.9      max  late plans  held\n");
  std::optional<Measurement> chosen;
  Measurement last;
  for (double c : cycles) {
    last = measure(c, seconds, work);
    std::printf("  %4.0f ms %7llu %9llu %9.3f ms %7.3f ms %8.3f ms %4llu/%-4llu  %s%s\n", c * 1e3,
                static_cast<unsigned long long>(last.ticks),
                static_cast<unsigned long long>(last.overruns), last.p99_s * 1e3, last.p999_s * 1e3,
                last.max_s * 1e3, static_cast<unsigned long long>(last.late_plans),
                static_cast<unsigned long long>(last.plans), last.held() ? "yes" : "no",
                last.failure.empty() ? "" : (" (" + last.failure + ")").c_str());
    std::fflush(stdout);
    if (last.held()) {
      chosen = last;
      break;
    }
  }
  const bool held = chosen.has_value();
  if (!chosen) chosen = last;
  std::printf("vcan-calibrate: cycle %.0f ms%s\n", chosen->cycle_s * 1e3,
              held ? "" : " (the slowest: no cycle held; the vcan tests may fail on timing)");
  if (!out.empty()) {
    std::ofstream f(out);
    f << "ANTISWAY_VCAN_CYCLE_S=" << seconds_text(chosen->cycle_s) << "\n"
      << "ANTISWAY_VCAN_CYCLE_HELD=" << (held ? 1 : 0) << "\n"
      << "ANTISWAY_VCAN_WAKEUP_P99_S=" << seconds_text(chosen->p99_s) << "\n"
      << "ANTISWAY_VCAN_WAKEUP_MAX_S=" << seconds_text(chosen->max_s) << "\n";
    if (!f) {
      std::fprintf(stderr, "vcan-calibrate: cannot write %s\n", out.c_str());
      return 1;
    }
  }
  return 0;
}
