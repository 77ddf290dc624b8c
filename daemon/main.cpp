// antiswayd: the anti-sway crane controller daemon (issue 4).
//
//   antiswayd --config FILE [--check-config]
//   antiswayd --config FILE [--simulate [--scenario FILE] [--out DIR]] [--duration S]
//             [--control-socket PATH]
//
// Order of start-up: configuration, the bus (SocketCAN, or with --simulate the in-process bus
// with crane-sim linked in), SDO commissioning of every node with the blocking client (before
// any thread starts), then the RT loop, MPC and logging threads (daemon/app/daemon_threads.hpp)
// while the main thread handles signals (signalfd), the control socket and sd_notify.
// SIGTERM/SIGINT: a controlled stop (reference 0 through the anti-sway scheme until cart and
// sway are at rest, then the drive disabled), then exit 0.
//
// --simulate runs the same daemon code in real time; crane-sim is stepped on the RT thread right
// after each tick, one physics period per SYNC the daemon sent (lockstep), so a late tick delays
// the simulated crane with it instead of changing its physics.

#include <poll.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "control/state_estimator.hpp"
#include "daemon/app/daemon_threads.hpp"
#include "daemon/app/event_log.hpp"
#include "daemon/app/trace_ring.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/config/config_error.hpp"
#include "daemon/config/daemon_config.hpp"
#include "daemon/core/daemon_assembly.hpp"
#include "daemon/core/mpc_stage.hpp"
#include "daemon/ctl/control_server.hpp"
#include "daemon/systemd/notify.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/crane_sim/sim_scenario.hpp"
#include "tools/scenario/metrics.hpp"
#include "tools/scenario/trace.hpp"

namespace {

namespace as = antisway;
using as::core::SupervisorState;

constexpr const char* kUsage =
    "usage: antiswayd --config FILE [--check-config]\n"
    "       antiswayd --config FILE [--simulate [--scenario FILE] [--out DIR]] [--duration S]\n"
    "  --config FILE          the daemon's YAML configuration (see config/antiswayd.yaml)\n"
    "  --check-config         report every error (file:line:column: key: message) and exit 2,\n"
    "                         or print what the configuration implies and exit 0\n"
    "  --simulate             drive crane-sim on the in-process bus instead of SocketCAN\n"
    "  --scenario FILE        crane-sim scenario (default config/sim/paper.yaml)\n"
    "  --out DIR              with --simulate: DIR/trace.csv, DIR/metrics.json and plots;\n"
    "                         on a real bus: DIR/trace.csv of the loop's state estimate\n"
    "  --duration S           run S seconds of loop time, then stop as on SIGTERM\n"
    "  --control-socket PATH  instead of the configuration's control.path\n";

struct Options {
  std::string config_path;
  bool check_config = false;
  bool simulate = false;
  std::string scenario_path;
  std::string out_dir;
  std::optional<double> duration_s;
  std::string control_socket;
};

std::string parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--config") {
      const char* v = value();
      if (!v) return "--config needs a file";
      o.config_path = v;
    } else if (a == "--check-config") {
      o.check_config = true;
    } else if (a == "--simulate") {
      o.simulate = true;
    } else if (a == "--scenario") {
      const char* v = value();
      if (!v) return "--scenario needs a file";
      o.scenario_path = v;
    } else if (a == "--out") {
      const char* v = value();
      if (!v) return "--out needs a directory";
      o.out_dir = v;
    } else if (a == "--control-socket") {
      const char* v = value();
      if (!v) return "--control-socket needs a path";
      o.control_socket = v;
    } else if (a == "--duration") {
      const char* v = value();
      if (!v) return "--duration needs a number of seconds";
      char* end = nullptr;
      const double d = std::strtod(v, &end);
      if (end == v || *end != '\0' || !(d > 0.0) || !std::isfinite(d)) {
        return std::string("--duration: '") + v + "' is not a positive number of seconds";
      }
      o.duration_s = d;
    } else {
      return "unknown argument '" + a + "'";
    }
  }
  if (o.config_path.empty()) return "--config is required";
  if (!o.simulate && !o.scenario_path.empty()) return "--scenario needs --simulate";
  return {};
}

// A relative path that does not exist from here is looked up in the source tree.
std::string resolve(const std::string& path) {
  namespace fs = std::filesystem;
  if (fs::exists(path) || fs::path(path).is_absolute()) return path;
  const fs::path in_source = fs::path(ANTISWAY_SOURCE_DIR) / path;
  return fs::exists(in_source) ? in_source.string() : path;
}

std::int64_t monotonic_ns() { return as::rt::monotonic_tick_clock().now_ns(); }

void print_config_error(const std::string& path, const as::config::ConfigError& e) {
  std::fprintf(stderr, "antiswayd: %s: %zu error(s):\n", path.c_str(), e.issues().size());
  for (const auto& issue : e.issues()) std::fprintf(stderr, "  %s\n", issue.to_string().c_str());
}

// crane-sim on the RT thread: one poll after each tick commits the RPDO, steps the physics on the
// SYNC and sends the TPDOs that the next tick reads. Records crane-scenario's trace rows (the true
// plant state before the step and the force the drive applied for it).
class SimulatedCrane final : public as::app::TickObserver {
 public:
  SimulatedCrane(as::crane_sim::CraneSim& sim, std::size_t max_rows) : sim_(sim) {
    rows_.reserve(max_rows);
  }
  void after_tick(std::int64_t now_ns, const as::core::RtCycle& cycle) noexcept override {
    try {
      const double t = sim_.time_s();
      const as::sim::PlantState truth = sim_.plant_state();
      const double payload_vel = sim_.plant().payload_velocity_mps();
      const std::uint64_t syncs_before = sim_.counters().syncs;
      sim_.poll(static_cast<std::uint64_t>(now_ns));
      if (sim_.counters().syncs == syncs_before || rows_.size() == rows_.capacity()) return;
      as::scenario::TraceRow row;
      row.t = t;
      row.w = cycle.output().reference_mps;
      row.payload_vel = payload_vel;
      row.cart_pos = truth.cart_pos_m;
      row.cart_vel = truth.cart_vel_mps;
      row.theta = truth.theta_rad;
      row.theta_dot = truth.theta_dot_rad_s;
      row.force = sim_.drive().last_force_n();
      row.force_ff = cycle.output().force_ff_n;
      row.disturbance = sim_.scenario().disturbance_n(t);
      rows_.push_back(row);
    } catch (...) {
      failed_ = true;
    }
  }
  const std::vector<as::scenario::TraceRow>& rows() const { return rows_; }
  bool failed() const { return failed_; }

 private:
  as::crane_sim::CraneSim& sim_;
  std::vector<as::scenario::TraceRow> rows_;
  bool failed_ = false;
};

const char* bus_state_name(as::drivers::BusState s) {
  switch (s) {
    case as::drivers::BusState::kErrorActive:
      return "error-active";
    case as::drivers::BusState::kErrorWarning:
      return "error-warning";
    case as::drivers::BusState::kErrorPassive:
      return "error-passive";
    case as::drivers::BusState::kBusOff:
      return "bus-off";
    case as::drivers::BusState::kDown:
      return "down";
  }
  return "unknown";
}

as::ctl::LatencyPercentiles percentiles(const as::rt::HistogramSnapshot& h) {
  return {h.p50_ns(), h.p99_ns(), h.p999_ns(), h.max_ns()};
}

as::ctl::DaemonStatus make_status(const as::app::DaemonThreads& threads,
                                  const as::core::CycleHealth& health,
                                  const as::config::DaemonConfig& config,
                                  const std::string& interface_name, std::int64_t started_ns) {
  as::ctl::DaemonStatus s;
  const as::app::LoopPublic loop = threads.loop_public();
  const as::app::MpcPublic mpc = threads.mpc_public();
  s.supervisor_state.assign(as::core::to_string(threads.state()));
  s.supervisor_reason.assign(loop.reason ? loop.reason : "");
  if (threads.state() == SupervisorState::kFault) {
    const bool emcy =
        health.last_emcy_code != 0 && health.last_emcy_node == config.can.drive.node.node_id;
    s.add_fault(emcy ? health.last_emcy_code : 0,
                std::string(loop.reason ? loop.reason : "") +
                    (emcy ? std::string(": ") + health.last_emcy_text : ""));
  }
  if (health.inclinometer_failed) {
    s.add_fault(0, std::string("inclinometer: ") + health.inclinometer_reason);
  }
  if (health.buttons_lost) s.add_fault(0, std::string("buttons: ") + health.buttons_reason);
  if (health.bus_state != as::drivers::BusState::kErrorActive && health.bus_reason[0]) {
    s.add_fault(0, std::string("CAN bus: ") + health.bus_reason);
  }
  if (health.degraded) s.degraded.assign(health.degraded_reason);
  s.last_fault_reset.assign(health.last_fault_reset);
  s.bus.tx_retried = health.tx_retried;
  s.bus.tx_dropped = health.tx_dropped;
  s.bus.recovery_attempts = health.bus_recovery_attempts;
  s.loop.ticks = loop.ticks;
  s.loop.overruns = loop.overruns;
  s.loop.wakeup_latency = percentiles(threads.wakeup_latency());
  s.loop.tick_compute = percentiles(threads.tick_compute());
  s.memory = threads.memory_statistics();
  s.mpc.solver.assign(config.controller.scheme.mpc.solver == as::control::QpSolverKind::kIpopt
                          ? "ipopt"
                          : "active-set");
  s.mpc.last_solve_ns = mpc.last_solve_ns;
  s.mpc.last_status.assign(as::control::to_string(mpc.last_status));
  s.mpc.solves = mpc.solves;
  s.mpc.fallbacks = mpc.discarded;
  s.bus.interface.assign(interface_name);
  s.bus.state.assign(bus_state_name(loop.bus_state));
  s.bus.tx_frames = loop.bus.tx_frames;
  s.bus.rx_frames = loop.bus.rx_frames;
  s.bus.tx_queue_full = loop.bus.tx_queue_full;
  s.bus.error_frames = loop.bus.error_frames;
  s.drive.present = true;
  s.drive.node_id = config.can.drive.node.node_id;
  s.drive.cia402_state.assign(
      as::drivers::cia402::to_string(as::drivers::cia402::decode_state(loop.statusword)));
  s.inclinometer.present = true;
  s.inclinometer.node_id = config.can.inclinometer.node.node_id;
  s.io.present = config.can.buttons.source == as::config::ButtonSource::kCan;
  s.io.node_id = config.can.buttons.node.node_id;
  s.scheme.assign(as::control::to_string(config.controller.scheme.kind));
  s.uptime_s = static_cast<double>(monotonic_ns() - started_ns) * 1e-9;
  return s;
}

void print_loop_statistics(const as::app::DaemonThreads& threads) {
  const as::app::LoopPublic loop = threads.loop_public();
  const as::app::MpcPublic mpc = threads.mpc_public();
  std::printf("loop: %llu ticks, %llu overruns, real-time scheduling %s\n",
              static_cast<unsigned long long>(loop.ticks),
              static_cast<unsigned long long>(loop.overruns),
              threads.realtime_scheduling() ? "on" : "off (best-effort)");
  std::printf("wake-up latency: %s\n", threads.wakeup_latency().summary().c_str());
  std::printf(
      "first second:    max wake-up latency %.3f ms, %llu overruns (set-up before the "
      "first deadline %.1f ms)\n",
      static_cast<double>(threads.first_second_max_latency_ns()) * 1e-6,
      static_cast<unsigned long long>(threads.first_second_overruns()),
      static_cast<double>(threads.setup_ns()) * 1e-6);
  std::printf("tick compute:    %s\n", threads.tick_compute().summary().c_str());
  const as::ctl::MemoryStatistics memory = threads.memory_statistics();
  std::printf(
      "RT thread minor page faults since the loop settled: %s, process: %llu, RSS %.1f MiB "
      "(locked %.1f MiB)\n",
      memory.rt_thread_minor_faults_since_settle < 0
          ? "- (the loop never settled)"
          : std::to_string(memory.rt_thread_minor_faults_since_settle).c_str(),
      static_cast<unsigned long long>(memory.process_minor_faults),
      static_cast<double>(memory.rss_bytes) / (1024.0 * 1024.0),
      static_cast<double>(memory.locked_bytes) / (1024.0 * 1024.0));
  std::printf("mpc: %llu solves, %llu failed, %llu discarded (deadline), max %.3f ms\n",
              static_cast<unsigned long long>(mpc.solves),
              static_cast<unsigned long long>(mpc.failures),
              static_cast<unsigned long long>(mpc.discarded), mpc.max_solve_ns * 1e-6);
  std::fflush(stdout);
}

// DIR/loop_stats.json: the loop's histograms (non-empty bins as [lower_ns, upper_ns, count]; the
// overflow bin's upper bound is -1), its percentiles (bin upper bounds, as in the status),
// overruns, page faults and resident memory, for tools/perf/rt_vs_cyclictest.sh. DIR/trace.csv,
// DIR/metrics.json and the plots: the simulated crane's run.
int write_outputs(const std::string& dir, const as::app::DaemonThreads& threads,
                  const std::vector<as::scenario::TraceRow>& rows, double duration_s,
                  const as::crane_sim::SimScenario& sim, const as::config::DaemonConfig& config) {
  std::filesystem::create_directories(dir);
  {
    const as::app::LoopPublic loop = threads.loop_public();
    const as::ctl::MemoryStatistics memory = threads.memory_statistics();
    std::string json =
        "{\"ticks\":" + std::to_string(loop.ticks) +
        ",\"overruns\":" + std::to_string(loop.overruns) +
        ",\"realtime_scheduling\":" + (threads.realtime_scheduling() ? "true" : "false") +
        ",\"period_ns\":" +
        std::to_string(std::llround(config.controller.scheme.pid.period_s * 1e9)) +
        ",\"setup_ns\":" + std::to_string(threads.setup_ns()) +
        ",\"first_second_max_latency_ns\":" +
        std::to_string(threads.first_second_max_latency_ns()) +
        ",\"first_second_overruns\":" + std::to_string(threads.first_second_overruns()) +
        ",\"later_max_latency_ns\":" + std::to_string(threads.later_max_latency_ns());
    auto histogram = [&json](const char* name, const as::rt::HistogramSnapshot& h) {
      char head[256];
      std::snprintf(head, sizeof head,
                    ",\"%s\":{\"count\":%llu,\"min\":%lld,\"p50\":%lld,\"p99\":%lld,"
                    "\"p99_9\":%lld,\"max\":%lld,\"mean\":%.1f,\"bins\":[",
                    name, static_cast<unsigned long long>(h.count()),
                    static_cast<long long>(h.min_ns()), static_cast<long long>(h.p50_ns()),
                    static_cast<long long>(h.p99_ns()), static_cast<long long>(h.p999_ns()),
                    static_cast<long long>(h.max_ns()), h.mean_ns());
      json += head;
      bool first = true;
      for (std::size_t b = 0; b < as::rt::HistogramSnapshot::kBuckets; ++b) {
        if (h.bucket_count(b) == 0) continue;
        const std::int64_t upper = b == as::rt::HistogramSnapshot::kOverflowBucket
                                       ? -1
                                       : as::rt::HistogramSnapshot::bucket_upper_ns(b);
        json += (first ? "[" : ",[") +
                std::to_string(as::rt::HistogramSnapshot::bucket_lower_ns(b)) + "," +
                std::to_string(upper) + "," + std::to_string(h.bucket_count(b)) + "]";
        first = false;
      }
      json += "]}";
    };
    histogram("wakeup_latency_ns", threads.wakeup_latency());
    histogram("tick_compute_ns", threads.tick_compute());
    json += ",\"memory\":{\"rt_thread_minor_faults_since_settle\":" +
            std::to_string(memory.rt_thread_minor_faults_since_settle) +
            ",\"settle_ticks\":" + std::to_string(as::app::DaemonThreads::kSettleTicks) +
            ",\"process_minor_faults\":" + std::to_string(memory.process_minor_faults) +
            ",\"process_major_faults\":" + std::to_string(memory.process_major_faults) +
            ",\"rss_bytes\":" + std::to_string(memory.rss_bytes) +
            ",\"locked_bytes\":" + std::to_string(memory.locked_bytes) + "}}\n";
    std::FILE* f = std::fopen((dir + "/loop_stats.json").c_str(), "w");
    if (!f || std::fputs(json.c_str(), f) < 0 || std::fclose(f) != 0) {
      spdlog::error("writing {}/loop_stats.json failed", dir);
      return 1;
    }
  }
  const std::vector<double>& solve_us = threads.solve_times_us();
  std::vector<as::scenario::TraceRow> trace;
  for (const auto& r : rows) {
    if (r.t < duration_s - 1e-9) trace.push_back(r);
  }
  as::scenario::write_trace_csv(dir + "/trace.csv", trace);
  const as::scenario::MetricWindows w =
      as::crane_sim::lockstep_windows(sim, config.controller.reference_speed_mps, duration_s);
  const as::scenario::Metrics m = as::scenario::compute_metrics(trace, w, solve_us);
  as::scenario::write_metrics_json(dir + "/metrics.json", m);
  spdlog::info("wrote {}/trace.csv ({} rows) and {}/metrics.json", dir, trace.size(), dir);
  const std::string label(as::control::to_string(config.controller.scheme.kind));
  const std::string cmd = "/usr/bin/python3 " ANTISWAY_SOURCE_DIR
                          "/tools/plot_scenario.py --out '" +
                          dir + "' --label '" + label + "' '" + dir + "'";
  if (std::system(cmd.c_str()) != 0) {
    spdlog::error("plotting failed: {}", cmd);
    return 1;
  }
  spdlog::info("plots in {}", dir);
  return 0;
}

// On a real bus the daemon knows only its estimate: the ring's rows, in crane-scenario's columns.
void write_estimate_trace(const std::string& dir, const as::app::TraceRing& ring,
                          std::optional<double> duration_s) {
  std::filesystem::create_directories(dir);
  std::vector<as::scenario::TraceRow> rows;
  for (const as::ctl::TraceRow& r : ring.newest(ring.capacity())) {
    if (duration_s && r.t_s >= *duration_s - 1e-9) continue;
    rows.push_back({r.t_s, r.w_mps, r.payload_vel_mps, r.cart_pos_m, r.cart_vel_mps, r.theta_rad,
                    r.theta_dot_radps, r.force_N, r.force_ff_N, r.disturbance_N});
  }
  as::scenario::write_trace_csv(dir + "/trace.csv", rows);
  spdlog::info("wrote {}/trace.csv ({} rows of the loop's state estimate)", dir, rows.size());
}

// `antiswayctl fault-reset`: the loop checks that the cause is gone and answers within a few
// ticks; the answer is its text.
as::ctl::FaultResetResult fault_reset(const as::app::DaemonThreads& threads,
                                      as::core::RtCycle& cycle) {
  const SupervisorState state = threads.state();
  if (state != SupervisorState::kFault && state != SupervisorState::kStopped) {
    return {false, std::string("no fault to reset (state ") + as::core::to_string(state) + ")"};
  }
  const as::core::CycleHealth before = cycle.health();
  cycle.request_fault_reset();
  for (int i = 0; i < 500; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const as::core::CycleHealth h = cycle.health();
    if (h.fault_resets_accepted != before.fault_resets_accepted) {
      return {true, h.last_fault_reset};
    }
    if (h.fault_resets_refused != before.fault_resets_refused) {
      return {false, h.last_fault_reset};
    }
  }
  return {false, "the loop did not answer within 0.5 s"};
}

int run(const Options& opt) {
  as::config::DaemonConfig config;
  try {
    config = as::config::load_daemon_config(opt.config_path);
  } catch (const as::config::ConfigError& e) {
    print_config_error(opt.config_path, e);
    return 2;
  }
  if (opt.check_config) {
    std::fputs(as::config::describe_daemon_config(config).c_str(), stdout);
    return 0;
  }
  spdlog::set_level(spdlog::level::from_str(config.logging.level));

  // Signals go to the main thread's signalfd only: blocked before any other thread exists.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  const int signal_fd = signalfd(-1, &signals, SFD_NONBLOCK | SFD_CLOEXEC);
  if (signal_fd < 0) {
    spdlog::error("signalfd: {}", std::strerror(errno));
    return 1;
  }

  // The bus.
  std::unique_ptr<as::drivers::InprocBus> inproc;
  std::unique_ptr<as::drivers::InprocBus::Endpoint> sim_endpoint;
  std::unique_ptr<as::drivers::CanBus> bus;
  std::unique_ptr<as::crane_sim::CraneSim> sim;
  as::crane_sim::SimScenario scenario;
  std::string interface_name = config.can.interface;
  if (opt.simulate) {
    const std::string path =
        resolve(opt.scenario_path.empty() ? "config/sim/paper.yaml" : opt.scenario_path);
    try {
      scenario = as::crane_sim::load_sim_scenario(path);
    } catch (const as::config::ConfigError& e) {
      print_config_error(path, e);
      return 2;
    }
    if (!config.can.drive.write_cycle_period &&
        std::abs(scenario.period_s - config.can.sync_period_s) > 1e-9) {
      // crane-sim steps its physics by the drive's 0x1006, or else by the scenario's period: with
      // neither at the SYNC period the plant would run slow or fast against the controller.
      spdlog::error(
          "--simulate: drive.write_cycle_period is false and {}'s timing.period_s = {} s differs "
          "from can.sync_period_s = {} s: the simulated crane would step {} s per SYNC. Set "
          "timing.period_s to the SYNC period or drive.write_cycle_period: true",
          path, scenario.period_s, config.can.sync_period_s, scenario.period_s);
      return 2;
    }
    inproc = std::make_unique<as::drivers::InprocBus>();
    bus = inproc->attach("daemon", 1 << 14);
    sim_endpoint = inproc->attach("crane-sim", 1 << 14);
    sim = std::make_unique<as::crane_sim::CraneSim>(*sim_endpoint, scenario,
                                                    as::crane_sim::Stepping::kLockstep);
    interface_name = "inproc";
    spdlog::info("simulating the crane of {} on the in-process bus (lockstep on SYNC)", path);
  } else {
    // Frames are time-stamped when the loop drains them, on the loop's monotonic clock (the
    // kernel's receive stamps are CLOCK_REALTIME, another time base).
    as::drivers::SocketCanBus::Options bus_options;
    bus_options.timestamps = false;
    bus = std::make_unique<as::drivers::SocketCanBus>(config.can.interface, bus_options);
    spdlog::info("on SocketCAN interface {}", config.can.interface);
  }

  as::systemd::Notifier notifier = as::systemd::Notifier::from_environment();
  if (!notifier.error().empty()) spdlog::warn("sd_notify: {}", notifier.error());

  as::app::EventQueue events;
  as::core::QueueEventSink<as::app::EventQueue> event_sink(events);
  as::core::SupervisorConfig supervisor_config;
  as::core::apply_safety(config.safety, supervisor_config);
  supervisor_config = as::core::make_supervisor_config(supervisor_config, config.controller);
  as::core::Supervisor supervisor(supervisor_config, &event_sink);

  // Commissioning, before any thread runs.
  const std::int64_t started_ns = monotonic_ns();
  if (sim) sim->power_on(static_cast<std::uint64_t>(started_ns));
  supervisor.begin_commissioning(monotonic_ns());
  notifier.status("commissioning");
  as::drivers::CommissioningOptions commissioning = as::config::commissioning_options(config.can);
  if (sim) {
    commissioning.sdo.idle = [&] { sim->poll(static_cast<std::uint64_t>(monotonic_ns())); };
  }
  commissioning.sdo.other_frames = [](const as::drivers::CanFrame&) {};  // boot-ups, heartbeats
  std::vector<as::drivers::CommissioningReport> reports;
  bool commissioned = true;
  for (const as::drivers::NodeCommissioning& plan : as::config::commissioning_plans(config.can)) {
    reports.push_back(as::drivers::commission_node(*bus, plan, commissioning));
    if (!reports.back().ok) {
      spdlog::error("commissioning: {}", reports.back().error);
      commissioned = false;
      break;
    }
    spdlog::info("commissioned {} (node {}, {} SDO transfers)", plan.name, plan.node,
                 reports.back().sdo_transfers);
  }
  supervisor.commissioning_finished(
      monotonic_ns(), commissioned,
      commissioned ? "all nodes commissioned" : "SDO commissioning failed");
  if (!commissioned) {
    notifier.status("commissioning failed");
    events.drain([](const as::core::CoreEvent& e) {
      spdlog::error("{}", as::app::describe_event(e, 0).text);
    });
    return 1;
  }

  // The daemon's objects, as the lockstep harness builds them.
  const as::config::ControllerConfig& controller = config.controller;
  std::unique_ptr<as::control::ControllerScheme> scheme =
      as::control::make_scheme(controller.scheme);
  scheme->reset(as::control::State::Zero());
  as::control::StateEstimator estimator(controller.estimator);
  as::core::MpcStage stage(*scheme);
  as::app::SnapshotMailbox snapshot_box;
  as::app::PlanMailbox plan_box;
  as::core::MailboxSnapshotSink<as::app::SnapshotMailbox> snapshots(snapshot_box);
  as::core::MailboxPlanSource<as::app::PlanMailbox> plans(plan_box);
  as::core::RtCycleConfig cycle_config = as::core::make_rt_cycle_config(
      config.can, controller, reports, as::core::StateSource::kKalman,
      config.safety.max_plan_age_periods);
  as::core::apply_safety(config.safety, cycle_config);
  const std::unique_ptr<as::control::FallbackScheme> fallback =
      as::core::make_fallback(controller, config.safety);
  std::unique_ptr<as::drivers::GpioInputs> gpio;
  if (config.can.buttons.source == as::config::ButtonSource::kGpio) {
    gpio = std::make_unique<as::drivers::GpioInputs>(as::config::gpio_inputs_config(config.can));
  }
  as::core::RtCycle cycle(cycle_config, *bus, *scheme, estimator, supervisor, snapshots, plans,
                          event_sink, gpio.get());
  cycle.set_fallback(fallback.get());

  const double pid_period_s = controller.scheme.pid.period_s;
  as::app::TraceRing trace(
      static_cast<std::size_t>(std::max(2.0, std::ceil(config.trace.ring_seconds / pid_period_s))));
  const double run_s = opt.duration_s.value_or(0.0);
  std::unique_ptr<SimulatedCrane> simulated;
  if (sim) {
    // Room for the run plus the controlled stop after it.
    simulated = std::make_unique<SimulatedCrane>(
        *sim, static_cast<std::size_t>((run_s + config.safety.stop_max_duration_s + 10.0) /
                                       pid_period_s));
  }

  as::app::ThreadSettings ts;
  ts.loop.lock_memory = config.rt.lock_memory;
  ts.loop.fifo_priority = config.rt.loop_priority;
  ts.loop.cpu = config.rt.loop_cpu;
  ts.mpc.lock_memory = false;  // mlockall is process-wide: done once by the loop thread
  ts.mpc.fifo_priority = config.rt.mpc_priority;
  ts.mpc.cpu = config.rt.mpc_cpu;
  ts.period_ns = static_cast<std::int64_t>(std::llround(pid_period_s * 1e9));
  ts.mpc_period_ticks = cycle_config.plan.period_ticks;
  if (controller.scheme.mpc.solver == as::control::QpSolverKind::kIpopt) {
    ts.mpc_deadline_s = config.safety.ipopt_deadline_s;
  }
  // The simulated crane advances one period per SYNC, so late ticks cannot endanger it: overruns
  // are counted and logged but do not fault the simulation.
  ts.overrun_fault_count = opt.simulate ? 0 : config.rt.overrun_fault_count;
  ts.overrun_window_s = config.rt.overrun_window_s;
  ts.rope_length_m = controller.scheme.mpc.model.rope_length_m;
  as::app::DaemonThreads threads(ts, cycle, supervisor, estimator, stage, snapshot_box, plan_box,
                                 events, *bus, &trace, simulated.get());

  std::unique_ptr<as::ctl::ControlServer> server;
  {
    as::ctl::ControlServerOptions so;
    so.socket_path = opt.control_socket.empty() ? config.control.path : opt.control_socket;
    so.group = config.control.group;
    so.max_trace_seconds = config.trace.ring_seconds;
    as::ctl::ControlHandlers handlers;
    handlers.status = [&] {
      return make_status(threads, cycle.health(), config, interface_name, started_ns);
    };
    handlers.trace = [&](double seconds) {
      return trace.newest(static_cast<std::size_t>(std::max(0.0, seconds / pid_period_s)));
    };
    handlers.fault_reset = [&] { return fault_reset(threads, cycle); };
    try {
      server = std::make_unique<as::ctl::ControlServer>(so, handlers);
      for (const std::string& w : server->warnings()) spdlog::warn("control socket: {}", w);
      spdlog::info("control socket {}", so.socket_path);
    } catch (const std::exception& e) {
      spdlog::warn("control socket not available (running without it): {}", e.what());
    }
  }

  threads.start();
  spdlog::info(
      "loop: set-up (memory locking, stack pre-fault, scheduling) took {:.1f} ms; first deadline "
      "in {:.0f} ms",
      static_cast<double>(threads.setup_ns()) * 1e-6,
      static_cast<double>(threads.origin_ns() - monotonic_ns()) * 1e-6);
  if (!threads.rt_warning().empty()) {
    spdlog::warn("real-time settings not fully permitted, running best-effort: {}",
                 threads.rt_warning());
  }

  // The main thread: signals, the control socket, systemd, the run's end.
  const std::optional<std::chrono::microseconds> ping = notifier.watchdog_ping_period();
  std::int64_t last_ping_ns = monotonic_ns();
  std::uint64_t ticks_at_last_ping = 0;
  SupervisorState last_state = threads.state();
  bool ready_sent = false, stop_requested = false;
  SupervisorState waiting_in = SupervisorState::kStartUp;
  std::int64_t stop_requested_ns = 0;
  const double stop_limit_s = config.safety.stop_max_duration_s +
                              supervisor_config.quick_stop_timeout_s +
                              supervisor_config.disable_timeout_s + 5.0;
  const std::uint64_t duration_ticks =
      opt.duration_s ? static_cast<std::uint64_t>(std::llround(*opt.duration_s / pid_period_s)) : 0;
  int exit_code = 0;
  auto request_stop = [&](const char* why) {
    if (stop_requested) return;
    stop_requested = true;
    stop_requested_ns = monotonic_ns();
    cycle.request_stop();
    spdlog::info("{}: controlled stop", why);
    notifier.stopping("controlled stop");
  };
  for (;;) {
    if (server) {
      server->serve_once(std::chrono::milliseconds(10));
    } else {
      pollfd pfd{signal_fd, POLLIN, 0};
      poll(&pfd, 1, 10);
    }
    signalfd_siginfo info{};
    while (read(signal_fd, &info, sizeof(info)) == static_cast<ssize_t>(sizeof(info))) {
      request_stop(info.ssi_signo == SIGTERM ? "SIGTERM" : "SIGINT");
    }
    const SupervisorState state = threads.state();
    if (state != last_state) {
      const as::app::LoopPublic loop = threads.loop_public();
      const std::string text =
          std::string(as::core::to_string(state)) + ": " + (loop.reason ? loop.reason : "");
      if (!ready_sent &&
          (state == SupervisorState::kReady || state == SupervisorState::kOperating)) {
        notifier.ready(text);
        ready_sent = true;
      } else {
        notifier.status(text);
      }
      last_state = state;
    }
    const std::int64_t now = monotonic_ns();
    if (ping && now - last_ping_ns >= ping->count() * 1000) {
      // Only while the loop is alive: a stuck loop lets systemd's watchdog act.
      const std::uint64_t ticks = threads.ticks();
      if (ticks != ticks_at_last_ping) notifier.watchdog();
      ticks_at_last_ping = ticks;
      last_ping_ns = now;
    }
    if (duration_ticks > 0 && threads.ticks() >= duration_ticks) request_stop("--duration reached");
    if (state == SupervisorState::kStopped && (stop_requested || opt.simulate)) {
      // Stopped without being asked (a node's trouble requested the stop): not a clean exit.
      if (!stop_requested) {
        spdlog::error("stopped without a stop request: {}", threads.loop_public().reason);
        exit_code = 1;
      }
      break;
    }
    if ((state == SupervisorState::kStopped || state == SupervisorState::kFault) &&
        state != waiting_in && !stop_requested) {
      // The cause is in the supervisor's line just before: the reason published with the state
      // may still be the previous one at this point.
      spdlog::error(
          "{}: the drive is stopped and disabled. Waiting for `antiswayctl fault-reset` once the "
          "cause is gone, or for SIGTERM",
          as::core::to_string(state));
    }
    waiting_in = state;
    if (state == SupervisorState::kFault && (stop_requested || opt.simulate)) {
      exit_code = 1;
      break;
    }
    if (simulated && simulated->failed()) {
      spdlog::error("the simulated crane failed");
      exit_code = 1;
      break;
    }
    if (stop_requested && static_cast<double>(now - stop_requested_ns) * 1e-9 > stop_limit_s) {
      spdlog::error("the stop did not complete within {:.0f} s (state {})", stop_limit_s,
                    as::core::to_string(state));
      exit_code = 1;
      break;
    }
  }
  // A few more ticks so the drive's answer to the last command is on the bus, then the end.
  const std::uint64_t end_tick = threads.ticks() + 20;
  while (threads.ticks() < end_tick) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  threads.request_quit();
  threads.join();
  server.reset();
  close(signal_fd);

  const as::app::LoopPublic loop = threads.loop_public();
  spdlog::info("final state {} ({}), drive statusword 0x{:04X} ({})",
               as::core::to_string(loop.state), loop.reason ? loop.reason : "", loop.statusword,
               as::drivers::cia402::to_string(as::drivers::cia402::decode_state(loop.statusword)));
  print_loop_statistics(threads);
  if (simulated && !opt.out_dir.empty()) {
    const double duration = run_s > 0.0 ? run_s : static_cast<double>(loop.ticks) * pid_period_s;
    try {
      if (write_outputs(opt.out_dir, threads, simulated->rows(), duration, scenario, config) != 0) {
        exit_code = 1;
      }
    } catch (const std::exception& e) {
      spdlog::error("writing {}: {}", opt.out_dir, e.what());
      exit_code = 1;
    }
  }
  if (!simulated && !opt.out_dir.empty()) {
    try {
      write_estimate_trace(opt.out_dir, trace, opt.duration_s);
    } catch (const std::exception& e) {
      spdlog::error("writing {}: {}", opt.out_dir, e.what());
      exit_code = 1;
    }
  }
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("antiswayd");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%H:%M:%S.%e antiswayd %l: %v");
  Options opt;
  if (const std::string err = parse(argc, argv, opt); !err.empty()) {
    std::fprintf(stderr, "antiswayd: %s\n%s", err.c_str(), kUsage);
    return 2;
  }
  try {
    return run(opt);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
