// crane-sim: the simulated crane (CiA 402 drive, CiA 410 inclinometer, CiA 401 I/O module
// around the nonlinear crane) on a SocketCAN interface. Logs go to stderr.
//
//   crane-sim --interface vcan0 --scenario config/sim/paper.yaml [--lockstep|--wall-clock]
//             [--duration S] [--trace FILE] [--free-run-after-ms MS]

#include <poll.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "common/config/config_error.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace {

using antisway::crane_sim::Stepping;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

constexpr const char* kUsage =
    "usage: crane-sim --interface IFACE --scenario FILE [--lockstep|--wall-clock] [--duration S]\n"
    "  --interface IFACE  SocketCAN interface, e.g. vcan0\n"
    "  --scenario FILE    scenario YAML (see config/sim/paper.yaml)\n"
    "  --lockstep         one physics period per SYNC received (default)\n"
    "  --wall-clock       physics on a 1 kHz timer, independent of SYNC\n"
    "  --duration S       stop after S seconds of simulated time (default: until SIGINT/SIGTERM)\n"
    "  --trace FILE       CSV of the true plant per physics step (time_s, cart_pos_m,\n"
    "                     cart_vel_mps, theta_rad, theta_dot_rad_s, drive_force_n, drive_state,\n"
    "                     trigger, buttons), kept in memory, written at exit (also on "
    "SIGINT/SIGTERM)\n"
    "  --free-run-after-ms MS  lockstep: once SYNCs stop for MS ms, step the physics on the\n"
    "                     wall clock until they come back (the master died; default: off)\n";

struct Options {
  std::string interface_name;
  std::string scenario_path;
  Stepping stepping = Stepping::kLockstep;
  std::optional<double> duration_s;
  std::string trace_path;
  int free_run_after_ms = 0;
};

// Returns an error message, or empty on success.
std::string parse(int argc, char** argv, Options& o) {
  bool stepping_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)name;
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--interface") {
      const char* v = value("--interface");
      if (!v) return "--interface needs an interface name";
      o.interface_name = v;
    } else if (a == "--scenario") {
      const char* v = value("--scenario");
      if (!v) return "--scenario needs a file";
      o.scenario_path = v;
    } else if (a == "--lockstep" || a == "--wall-clock") {
      const Stepping s = a == "--lockstep" ? Stepping::kLockstep : Stepping::kWallClock;
      if (stepping_given && s != o.stepping)
        return "--lockstep and --wall-clock exclude each other";
      stepping_given = true;
      o.stepping = s;
    } else if (a == "--duration") {
      const char* v = value("--duration");
      if (!v) return "--duration needs a number of seconds";
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(v, &end);
      if (end == v || *end != '\0' || errno != 0 || !(d > 0.0)) {
        return std::string("--duration: '") + v + "' is not a positive number of seconds";
      }
      o.duration_s = d;
    } else if (a == "--trace") {
      const char* v = value("--trace");
      if (!v) return "--trace needs a file";
      o.trace_path = v;
    } else if (a == "--free-run-after-ms") {
      const char* v = value("--free-run-after-ms");
      if (!v) return "--free-run-after-ms needs a number of milliseconds";
      char* end = nullptr;
      errno = 0;
      const long ms = std::strtol(v, &end, 10);
      if (end == v || *end != '\0' || errno != 0 || ms <= 0 || ms > 600'000) {
        return std::string("--free-run-after-ms: '") + v + "' is not 1..600000 milliseconds";
      }
      o.free_run_after_ms = static_cast<int>(ms);
    } else {
      return "unknown argument '" + a + "'";
    }
  }
  if (o.interface_name.empty()) return "--interface is required";
  if (o.scenario_path.empty()) return "--scenario is required";
  if (o.free_run_after_ms > 0 && o.stepping != Stepping::kLockstep) {
    return "--free-run-after-ms applies to --lockstep only";
  }
  return {};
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
  if (const std::string err = parse(argc, argv, opt); !err.empty()) {
    std::fprintf(stderr, "crane-sim: %s\n%s", err.c_str(), kUsage);
    return 2;
  }

  antisway::crane_sim::SimScenario scenario;
  try {
    scenario = antisway::crane_sim::load_sim_scenario(opt.scenario_path);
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
    // The trace is written however the loop ends (signal, duration, poll error).
    struct TraceWriter {
      const antisway::crane_sim::CraneSim& sim;
      const std::string& path;
      ~TraceWriter() {
        if (path.empty()) return;
        if (antisway::crane_sim::write_trace_csv(path, sim.trace())) {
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
          antisway::crane_sim::SimDevice::kIo}) {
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
