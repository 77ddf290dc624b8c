// crane-sim: the simulated crane (CiA 402 drive, CiA 410 inclinometer, CiA 401 I/O module
// around the nonlinear crane) on a SocketCAN interface. Logs go to stderr.
//
//   crane-sim --interface vcan0 --scenario config/sim/paper.yaml [--lockstep|--wall-clock]
//             [--duration S] [--trace FILE] [--free-run-after-ms MS]   (--help, --version)

#include <poll.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "common/config/config_error.hpp"
#include "daemon/app/run_command_line.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace {

using antisway::crane_sim::Stepping;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options {
  std::string interface_name;
  std::string scenario_path;
  Stepping stepping = Stepping::kLockstep;
  std::optional<double> duration_s;
  std::string trace_path;
  int free_run_after_ms = 0;
  bool extra_default_pdos = false;
  bool sync_catch_up = false;
};

// Parses argv into `o`; an exit code when the program must end now (--help, --version: 0; a
// usage error: 2, the message naming the option).
std::optional<int> parse(int argc, char** argv, Options& o) {
  CLI::App app{
      "crane-sim: the simulated crane (CiA 402 drive, CiA 410 inclinometer, CiA 401 I/O module "
      "around the nonlinear crane) on a SocketCAN interface",
      "crane-sim"};
  app.set_version_flag("--version", std::string("crane-sim ") + ANTISWAY_VERSION);
  app.add_option("--interface", o.interface_name, "SocketCAN interface, e.g. vcan0")->required();
  app.add_option("--scenario", o.scenario_path, "scenario YAML (see config/sim/paper.yaml)")
      ->required();
  bool lockstep = false, wall_clock = false;
  CLI::Option* lock =
      app.add_flag("--lockstep", lockstep, "one physics period per SYNC received (default)");
  CLI::Option* wall =
      app.add_flag("--wall-clock", wall_clock, "physics on a 1 kHz timer, independent of SYNC");
  lock->excludes(wall);
  double duration_s = 0.0;
  CLI::Option* duration =
      app.add_option("--duration", duration_s,
                     "stop after S seconds of simulated time (default: until SIGINT/SIGTERM)")
          ->check(CLI::PositiveNumber);
  app.add_option("--trace", o.trace_path,
                 "CSV of the true plant per physics step (time_s, cart_pos_m, cart_vel_mps, "
                 "theta_rad, theta_dot_rad_s, drive_force_n, drive_state, trigger, buttons), kept "
                 "in memory, written at exit (also on SIGINT/SIGTERM)");
  CLI::Option* free_run =
      app.add_option("--free-run-after-ms", o.free_run_after_ms,
                     "lockstep: once SYNCs stop for MS ms, step the physics on the wall clock "
                     "until they come back (the master died; default: off)")
          ->check(CLI::Range(1, 600'000));
  free_run->excludes(wall);
  app.add_flag("--sync-catch-up", o.sync_catch_up,
               "lockstep: a SYNC that comes periods late first steps the physics through the "
               "periods it missed, the drive holding its set-point, as the master's loop catches "
               "them up (default: one step per SYNC; the periods are counted on this process's "
               "receive times, whose jitter on a loaded machine can be taken for missed periods)")
      ->excludes(wall);
  app.add_flag("--extra-default-pdos", o.extra_default_pdos,
               "the drive comes up with RPDO2..4 (each with the controlword) and TPDO3..4 valid, "
               "as some drives ship (same as the scenario's drive.extra_default_pdos: true)");
  if (const auto code = antisway::app::parse_command_line(app, argc, argv)) return code;
  if (wall_clock) o.stepping = Stepping::kWallClock;
  if (duration->count() > 0) o.duration_s = duration_s;
  return std::nullopt;
}

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("crane-sim");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%H:%M:%S.%e crane-sim %l: %v");

  Options opt;
  if (const auto code = parse(argc, argv, opt)) return *code;

  antisway::crane_sim::SimScenario scenario;
  try {
    scenario = antisway::crane_sim::load_sim_scenario(opt.scenario_path);
    if (opt.extra_default_pdos) scenario.drive.extra_default_pdos = true;
  } catch (const antisway::config::ConfigError& e) {
    std::fprintf(stderr, "crane-sim: scenario '%s' is not valid:\n", opt.scenario_path.c_str());
    for (const auto& issue : e.issues()) std::fprintf(stderr, "  %s\n", issue.to_string().c_str());
    return 1;
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  try {
    antisway::drivers::SocketCanBus bus(opt.interface_name);
    antisway::crane_sim::CraneSim sim(bus, scenario, opt.stepping);
    if (!opt.trace_path.empty()) sim.record_trace(200'000);
    sim.set_free_run_after_ns(static_cast<std::uint64_t>(opt.free_run_after_ms) * 1'000'000u);
    sim.set_catch_up_on_sync(opt.stepping == Stepping::kLockstep && opt.sync_catch_up);
    // The trace is written however the loop ends (signal, duration, poll error).
    struct TraceWriter {
      const antisway::crane_sim::CraneSim& sim;
      const std::string& path;
      ~TraceWriter() {
        if (path.empty()) return;
        if (antisway::crane_sim::write_trace_csv(path, sim.trace(), sim.has_hoist())) {
          spdlog::info("trace: {} rows to {}", sim.trace().size(), path);
        } else {
          spdlog::error("trace: cannot write {}", path);
        }
      }
    } trace_writer{sim, opt.trace_path};
    spdlog::info(
        "on {}: drive node {}, inclinometer node {}, I/O node {}, {} stepping, period {} s",
        opt.interface_name, scenario.drive.node, scenario.inclinometer.node, scenario.io.node,
        opt.stepping == Stepping::kLockstep ? "lockstep (per SYNC)" : "wall-clock", sim.period_s());
    if (sim.has_hoist()) {
      spdlog::info("hoist drive node {}: rope {} m in [{}, {}] m, {:.1f} increments per metre",
                   scenario.hoist->node, scenario.hoist->initial_rope_length_m,
                   scenario.hoist->min_rope_length_m, scenario.hoist->max_rope_length_m,
                   sim.hoist().increments_per_metre());
    }
    sim.power_on(monotonic_ns());
    const auto period_ns = static_cast<std::uint64_t>(sim.period_s() * 1e9);
    std::uint64_t next_tick_ns = monotonic_ns() + period_ns;
    while (!g_stop) {
      const std::uint64_t now = monotonic_ns();
      if (opt.stepping == Stepping::kWallClock && now >= next_tick_ns) {
        sim.step();
        next_tick_ns += period_ns;
        // Far behind (suspended, overloaded): skip the lost ticks instead of racing.
        if (now > next_tick_ns + 100 * period_ns) next_tick_ns = now + period_ns;
      }
      sim.poll(now);
      if (opt.duration_s && sim.time_s() >= *opt.duration_s) break;
      // Sleep until a frame arrives or the next timer (1 ms granularity for heartbeats).
      const std::uint64_t after = monotonic_ns();
      std::uint64_t wait_ns = 1'000'000;
      if (opt.stepping == Stepping::kWallClock) {
        wait_ns = next_tick_ns > after ? std::min(wait_ns, next_tick_ns - after) : 0;
      }
      pollfd pfd{bus.fd(), POLLIN, 0};
      const timespec timeout{0, static_cast<long>(wait_ns)};
      if (ppoll(&pfd, 1, &timeout, nullptr) < 0 && errno != EINTR) {
        spdlog::error("poll on {}: {}", opt.interface_name, std::strerror(errno));
        return 1;
      }
    }
    const auto& c = sim.counters();
    spdlog::info(
        "stopped at t={:.3f} s: {} steps ({} free-running), {} SYNCs, {} frames received, cart at "
        "{:.4f} m",
        sim.time_s(), c.steps, c.free_run_steps, c.syncs, c.frames_received,
        sim.plant_state().cart_pos_m);
    for (const auto device :
         {antisway::crane_sim::SimDevice::kDrive, antisway::crane_sim::SimDevice::kInclinometer,
          antisway::crane_sim::SimDevice::kIo, antisway::crane_sim::SimDevice::kHoist}) {
      if (device == antisway::crane_sim::SimDevice::kHoist && !sim.has_hoist()) continue;
      const auto& n = sim.node(device).counters();
      spdlog::info(
          "node {} ({}): {} frames sent, {} refused by the bus, {} heartbeats, {} EMCYs, {} "
          "master heartbeat timeouts",
          sim.node(device).id(), antisway::crane_sim::to_string(device), n.frames_sent,
          n.sends_refused, n.heartbeats_sent, n.emcys_sent, n.master_heartbeat_timeouts);
    }
  } catch (const antisway::drivers::SocketCanError& e) {
    std::fprintf(stderr, "crane-sim: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
