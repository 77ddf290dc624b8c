#include "daemon/app/daemon_run.hpp"

#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "control/state_estimator.hpp"
#include "daemon/app/commission_nodes.hpp"
#include "daemon/app/event_log.hpp"
#include "daemon/app/loop_stats_json.hpp"
#include "daemon/app/trace_ring.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/config/lab_crane_defaults.hpp"
#include "daemon/core/daemon_assembly.hpp"
#include "daemon/core/mpc_stage.hpp"
#include "daemon/ctl/control_server.hpp"
#include "daemon/ctl/trace_csv.hpp"
#include "daemon/systemd/notify.hpp"
#include "drivers/canopen/nmt.hpp"
#include "drivers/devices/cia402_state.hpp"

namespace antisway::app {
namespace {

using core::SupervisorState;

std::int64_t monotonic_ns() { return rt::monotonic_tick_clock().now_ns(); }

// Throws std::runtime_error naming the file when it cannot be written completely.
void write_text_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  const bool written = f && std::fputs(text.c_str(), f) >= 0;
  const bool closed = f && std::fclose(f) == 0;
  if (!written || !closed) throw std::runtime_error("writing " + path + " failed");
}

const char* bus_state_name(drivers::BusState s) {
  switch (s) {
    case drivers::BusState::kErrorActive:
      return "error-active";
    case drivers::BusState::kErrorWarning:
      return "error-warning";
    case drivers::BusState::kErrorPassive:
      return "error-passive";
    case drivers::BusState::kBusOff:
      return "bus-off";
    case drivers::BusState::kDown:
      return "down";
  }
  return "unknown";
}

ctl::LatencyPercentiles percentiles(const rt::HistogramSnapshot& h) {
  return {h.p50_ns(), h.p99_ns(), h.p999_ns(), h.max_ns()};
}

ctl::DaemonStatus make_status(const DaemonThreads& threads, const core::CycleHealth& health,
                              const config::DaemonConfig& config, const std::string& interface_name,
                              std::int64_t started_ns) {
  ctl::DaemonStatus s;
  const LoopPublic loop = threads.loop_public();
  const MpcPublic mpc = threads.mpc_public();
  s.supervisor_state.assign(core::to_string(threads.state()));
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
  if (health.bus_state != drivers::BusState::kErrorActive && health.bus_reason[0]) {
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
  s.mpc.solver.assign(config.controller.scheme.mpc.solver == control::QpSolverKind::kIpopt
                          ? "ipopt"
                          : "active-set");
  s.mpc.last_solve_ns = mpc.last_solve_ns;
  s.mpc.last_status.assign(control::to_string(mpc.last_status));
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
      drivers::cia402::to_string(drivers::cia402::decode_state(loop.statusword)));
  s.inclinometer.present = true;
  s.inclinometer.node_id = config.can.inclinometer.node.node_id;
  s.io.present = config.can.buttons.source == config::ButtonSource::kCan;
  s.io.node_id = config.can.buttons.node.node_id;
  const std::int64_t now_ns = monotonic_ns();
  const auto heartbeat = [&](const core::CycleHealth::NodeHeartbeat& h, ctl::NodeStatus& n) {
    if (h.nmt_state == core::CycleHealth::kNoHeartbeat) return;
    n.nmt_state.assign(
        drivers::canopen::to_string(static_cast<drivers::canopen::NmtState>(h.nmt_state)));
    n.heartbeat_age_ns =
        std::max<std::int64_t>(0, now_ns - static_cast<std::int64_t>(h.last_heartbeat_ns));
  };
  heartbeat(health.drive_heartbeat, s.drive);
  heartbeat(health.inclinometer_heartbeat, s.inclinometer);
  if (s.io.present) heartbeat(health.io_heartbeat, s.io);
  s.scheme.assign(control::to_string(config.controller.scheme.kind));
  s.rope.configured_m = health.rope_configured_m;
  s.rope.estimated_m = health.rope_estimated_m;
  s.rope.filter_m = health.rope_filter_m;
  if (health.hoist.present && config.can.hoist) {
    s.hoist.present = true;
    s.hoist.state.assign(core::to_string(health.hoist.state));
    s.hoist.rope_valid = health.hoist.rope_valid;
    s.hoist.rope_length_m = health.hoist.rope_length_m;
    s.hoist.rope_speed_mps = health.hoist.rope_speed_mps;
    s.hoist.reference_mps = health.hoist.reference_mps;
    s.hoist.limit.assign(control::to_string(health.hoist.limit));
    s.hoist.last_fault.assign(health.hoist.last_fault ? health.hoist.last_fault : "");
    s.hoist_node.present = true;
    s.hoist_node.node_id = config.can.hoist->node.node_id;
    heartbeat(health.hoist.heartbeat, s.hoist_node);
  }
  const core::JogReport& jog = health.jog;
  s.jog.id = jog.id;
  if (jog.id > 0) s.jog.phase.assign(core::to_string(jog.phase));
  s.jog.reason.assign(jog.reason ? jog.reason : "");
  s.jog.drive_mode.assign(config.can.drive.mode == drivers::cia402::Mode::kCyclicSynchronousVelocity
                              ? "velocity"
                              : "torque");
  s.jog.speed_mps = jog.speed_mps;
  s.jog.distance_m = jog.distance_m;
  s.jog.elapsed_s = jog.elapsed_s;
  s.jog.travel_m = jog.travel_m;
  s.jog.mean_velocity_mps = jog.mean_velocity_mps;
  s.jog.initial_sway_rad = jog.initial_sway_rad;
  s.jog.expected_sway_rad = jog.expected_sway_rad;
  s.jog.sway_peak_rad = jog.sway_peak_rad;
  s.jog.sway_correlation = jog.sway_correlation;
  s.jog.theta_samples = jog.theta_samples;
  s.jog.drive_disabled = jog.drive_disabled;
  s.jog.invert_direction = config.can.drive.scaling.invert_direction;
  s.jog.invert_sign = config.can.inclinometer.invert_sign;
  s.uptime_s = static_cast<double>(monotonic_ns() - started_ns) * 1e-9;
  return s;
}

void print_loop_statistics(const DaemonThreads& threads) {
  const LoopPublic loop = threads.loop_public();
  const MpcPublic mpc = threads.mpc_public();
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
  const ctl::MemoryStatistics memory = threads.memory_statistics();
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
  std::printf(
      "drive feedback:  %llu ticks without both TPDOs of their SYNC (predicted only; on %llu an "
      "earlier SYNC's answer or half a pair came), %llu recounts (a TPDO taken as lost)\n",
      static_cast<unsigned long long>(loop.stale_feedback_ticks),
      static_cast<unsigned long long>(loop.old_feedback_ticks),
      static_cast<unsigned long long>(loop.feedback_recounts));
  std::printf(
      "slope feedback:  %llu slopes of an earlier SYNC than the drive's (corrected at their age), "
      "%llu older than the filter's history (not used), at most %llu SYNCs behind\n",
      static_cast<unsigned long long>(loop.aged_slopes),
      static_cast<unsigned long long>(loop.too_old_slopes),
      static_cast<unsigned long long>(loop.max_slope_age_periods));
  std::printf("mpc plans:       %llu taken, %llu late (two or more ticks after their snapshot)\n",
              static_cast<unsigned long long>(loop.plans_taken),
              static_cast<unsigned long long>(loop.late_plans_taken));
  std::printf("late ticks:      %llu (they caught up %llu missed periods)\n",
              static_cast<unsigned long long>(loop.late_ticks),
              static_cast<unsigned long long>(loop.caught_up_periods));
  std::printf("state estimate:  %llu restarts (not finite), %llu filters retuned for the rope\n",
              static_cast<unsigned long long>(loop.estimator_resets),
              static_cast<unsigned long long>(loop.estimator_retunes));
  std::fflush(stdout);
}

// `antiswayctl fault-reset`: the loop checks that the cause is gone and answers within a few
// ticks; the answer is its text.
ctl::FaultResetResult fault_reset(const DaemonThreads& threads, core::RtCycle& cycle) {
  const SupervisorState state = threads.state();
  if (state != SupervisorState::kFault && state != SupervisorState::kStopped) {
    return {false, std::string("no fault to reset (state ") + core::to_string(state) + ")"};
  }
  const core::CycleHealth before = cycle.health();
  cycle.request_fault_reset();
  for (int i = 0; i < 500; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const core::CycleHealth h = cycle.health();
    if (h.fault_resets_accepted != before.fault_resets_accepted) {
      return {true, h.last_fault_reset};
    }
    if (h.fault_resets_refused != before.fault_resets_refused) {
      return {false, h.last_fault_reset};
    }
  }
  return {false, "the loop did not answer within 0.5 s"};
}

// `antiswayctl jog`: the loop starts or refuses it within a tick or two; the jog itself then runs
// for seconds and its report is in the status.
ctl::JogStartResult start_jog(const DaemonThreads& threads, core::RtCycle& cycle,
                              const ctl::JogCommand& command, std::uint32_t& last_id) {
  const SupervisorState state = threads.state();
  if (state != SupervisorState::kReady) {
    return {false, 0,
            std::string("the supervisor is ") + core::to_string(state) +
                "; a jog starts only from ready (drive enabled, crane at rest, no button pressed)"};
  }
  const std::uint32_t id = ++last_id;
  cycle.request_jog({id, command.speed_mps, command.distance_m});
  for (int i = 0; i < 500; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    const core::JogReport r = cycle.health().jog;
    if (r.id != id || r.phase == core::JogPhase::kNone) continue;
    if (r.phase == core::JogPhase::kRefused) return {false, id, r.reason};
    char text[160];
    std::snprintf(text, sizeof text,
                  "%.3f m %s at %.3f m/s, anti-sway off (antiswayctl status shows its progress)",
                  command.distance_m, command.speed_mps < 0 ? "backward" : "forward",
                  std::abs(command.speed_mps));
    return {true, id, text};
  }
  return {false, id, "the loop did not answer within 0.5 s"};
}

}  // namespace

void write_loop_stats_json(const std::string& dir, const DaemonThreads& threads, double period_s) {
  std::filesystem::create_directories(dir);
  const LoopPublic loop = threads.loop_public();
  LoopStats stats;
  stats.ticks = loop.ticks;
  stats.overruns = loop.overruns;
  stats.realtime_scheduling = threads.realtime_scheduling();
  stats.period_ns = std::llround(period_s * 1e9);
  stats.setup_ns = threads.setup_ns();
  stats.first_second_max_latency_ns = threads.first_second_max_latency_ns();
  stats.first_second_overruns = threads.first_second_overruns();
  stats.later_max_latency_ns = threads.later_max_latency_ns();
  stats.wakeup_latency = threads.wakeup_latency();
  stats.tick_compute = threads.tick_compute();
  stats.memory = threads.memory_statistics();
  stats.settle_ticks = DaemonThreads::kSettleTicks;
  write_text_file(dir + "/loop_stats.json", loop_stats_json(stats));
}

void write_estimate_trace(const std::string& dir, const TraceRing& ring,
                          std::optional<double> duration_s) {
  std::filesystem::create_directories(dir);
  std::vector<ctl::TraceRow> rows;
  for (const ctl::TraceRow& r : ring.newest(ring.capacity())) {
    if (duration_s && r.t_s >= *duration_s - 1e-9) continue;
    rows.push_back(r);
  }
  std::string csv = std::string(ctl::kTraceCsvHeader) + "\n";
  ctl::append_trace_csv_rows(csv, rows);
  const std::string path = dir + "/trace.csv";
  write_text_file(path, csv);
  spdlog::info("wrote {} ({} rows of the loop's state estimate)", path, rows.size());
}

int run_daemon(const config::DaemonConfig& config, drivers::CanBus& bus,
               const RunOptions& options) {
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

  systemd::Notifier notifier = systemd::Notifier::from_environment();
  if (!notifier.error().empty()) spdlog::warn("sd_notify: {}", notifier.error());

  EventQueue events;
  core::QueueEventSink<EventQueue> event_sink(events);
  core::SupervisorConfig supervisor_config;
  core::apply_safety(config.safety, supervisor_config);
  supervisor_config = core::make_supervisor_config(supervisor_config, config.controller);
  core::Supervisor supervisor(supervisor_config, &event_sink);

  // Commissioning, before any thread runs.
  const std::int64_t started_ns = monotonic_ns();
  if (options.plant) options.plant->power_on(started_ns);
  supervisor.begin_commissioning(monotonic_ns());
  // The first notification finds an unusable NOTIFY_SOCKET (libsystemd checks it on sending).
  if (!notifier.status("commissioning") && notifier.enabled()) {
    spdlog::warn("sd_notify: {}", notifier.error());
  }
  std::vector<drivers::CommissioningReport> reports;
  const bool commissioned = commission_nodes(config, bus, options.plant, reports);
  supervisor.commissioning_finished(
      monotonic_ns(), commissioned,
      commissioned ? "all nodes commissioned" : "SDO commissioning failed");
  if (!commissioned) {
    notifier.status("commissioning failed");
    // Each at its own level: "start-up -> commissioning" stays info, the failure is the error.
    events.drain([](const core::CoreEvent& e) { log_event_line(describe_event(e, 0)); });
    return 1;
  }

  // The daemon's objects, as the lockstep harness builds them.
  const config::ControllerConfig& controller = config.controller;
  std::unique_ptr<control::ControllerScheme> scheme = control::make_scheme(controller.scheme);
  scheme->reset(control::State::Zero());
  spdlog::info("controller: scheme {}, PID {:g} ms, MPC {:g} ms, rope {:g} m (configured)",
               control::to_string(controller.scheme.kind), controller.scheme.pid.period_s * 1e3,
               controller.scheme.mpc.period_s * 1e3, controller.scheme.mpc.model.rope_length_m);
  const std::string lab_crane =
      config::lab_crane_warning(controller.scheme.mpc.model, controller.scheme.mpc.limits);
  if (!lab_crane.empty()) spdlog::warn("{}", lab_crane);
  control::StateEstimator estimator(controller.estimator);
  // The MPC thread's plan reaches the loop on the tick after its snapshot; the offline
  // comparisons model that hand-over (scenario::RunOptions::plan_handover_ticks).
  core::MpcStage stage(*scheme);
  SnapshotMailbox snapshot_box;
  PlanMailbox plan_box;
  core::MailboxSnapshotSink<SnapshotMailbox> snapshots(snapshot_box);
  core::MailboxPlanSource<PlanMailbox> plans(plan_box);
  core::RtCycleConfig cycle_config =
      core::make_rt_cycle_config(config.can, controller, reports, core::StateSource::kKalman,
                                 config.safety.max_plan_age_periods);
  core::apply_safety(config.safety, cycle_config);
  cycle_config.catch_up_late_ticks = config.rt.catch_up_late_ticks;
  const std::unique_ptr<control::FallbackScheme> fallback =
      core::make_fallback(controller, config.safety);
  std::unique_ptr<drivers::GpioInputs> gpio;
  if (config.can.buttons.source == config::ButtonSource::kGpio) {
    gpio = std::make_unique<drivers::GpioInputs>(config::gpio_inputs_config(config.can));
  }
  const core::EstimatorRetuning retuning =
      core::make_estimator_retuning(controller.scheme, controller.estimator, estimator,
                                    /*measured_rope=*/config.can.hoist.has_value());
  core::RtCycle cycle(cycle_config, bus, *scheme, estimator, supervisor, snapshots, plans,
                      event_sink, gpio.get());
  cycle.set_fallback(fallback.get());
  stage.set_retuner(retuning.retuner.get());
  cycle.set_estimator_handover(retuning.handover.get());

  const double pid_period_s = controller.scheme.pid.period_s;
  TraceRing trace(
      static_cast<std::size_t>(std::max(2.0, std::ceil(config.trace.ring_seconds / pid_period_s))));
  ThreadSettings ts;
  ts.loop.lock_memory = config.rt.lock_memory;
  ts.loop.fifo_priority = config.rt.loop_priority;
  ts.loop.cpu = config.rt.loop_cpu;
  ts.mpc.lock_memory = false;  // mlockall is process-wide: done once by the loop thread
  ts.mpc.fifo_priority = config.rt.mpc_priority;
  ts.mpc.cpu = config.rt.mpc_cpu;
  ts.period_ns = static_cast<std::int64_t>(std::llround(pid_period_s * 1e9));
  ts.mpc_period_ticks = cycle_config.plan.period_ticks;
  if (controller.scheme.mpc.solver == control::QpSolverKind::kIpopt) {
    ts.mpc_deadline_s = config.safety.ipopt_deadline_s;
  }
  // The simulated crane advances one period per SYNC, so late ticks cannot endanger it: overruns
  // are counted and logged but do not fault the simulation.
  ts.overrun_fault_count = options.plant ? 0 : config.rt.overrun_fault_count;
  ts.overrun_window_s = config.rt.overrun_window_s;
  DaemonThreads threads(ts, cycle, supervisor, estimator, stage, snapshot_box, plan_box, events,
                        bus, &trace, options.plant);

  std::unique_ptr<ctl::ControlServer> server;
  {
    ctl::ControlServerOptions so;
    so.socket_path = options.control_socket.empty() ? config.control.path : options.control_socket;
    so.group = config.control.group;
    so.max_trace_seconds = config.trace.ring_seconds;
    ctl::ControlHandlers handlers;
    handlers.status = [&] {
      return make_status(threads, cycle.health(), config, options.interface_name, started_ns);
    };
    handlers.trace = [&](double seconds) {
      return trace.newest(static_cast<std::size_t>(std::max(0.0, seconds / pid_period_s)));
    };
    handlers.fault_reset = [&] { return fault_reset(threads, cycle); };
    handlers.jog = [&, last_jog_id = std::uint32_t{0}](const ctl::JogCommand& c) mutable {
      return start_jog(threads, cycle, c, last_jog_id);
    };
    so.jog.max_speed_mps =
        std::min(cycle_config.jog.max_speed_mps, cycle_config.jog.cart_velocity_limit_mps);
    so.jog.max_distance_m = cycle_config.jog.max_distance_m;
    try {
      server = std::make_unique<ctl::ControlServer>(so, handlers);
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
      options.duration_s
          ? static_cast<std::uint64_t>(std::llround(*options.duration_s / pid_period_s))
          : 0;
  int exit_code = 0;
  // `why` for this log line, `reason` (a literal) for the supervisor's transition.
  auto request_stop = [&](const char* why, const char* reason) {
    if (stop_requested) return;
    stop_requested = true;
    stop_requested_ns = monotonic_ns();
    cycle.request_stop(reason);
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
      request_stop(info.ssi_signo == SIGTERM ? "SIGTERM" : "SIGINT", "stop requested (signal)");
    }
    const SupervisorState state = threads.state();
    if (state != last_state) {
      const LoopPublic loop = threads.loop_public();
      const std::string text =
          std::string(core::to_string(state)) + ": " + (loop.reason ? loop.reason : "");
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
    if (duration_ticks > 0 && threads.ticks() >= duration_ticks) {
      request_stop("run duration reached", "stop requested (run duration reached)");
    }
    // The simulated run ends at a stop nobody asked for, but not at the end of a jog that
    // disabled the drive: its report is for antiswayctl to read, and the run goes on to its end.
    const bool stopped_by_jog = cycle.health().jog.drive_disabled;
    const bool plant_ends = options.plant && options.plant_ends_at_fault;
    if (state == SupervisorState::kStopped && (stop_requested || (plant_ends && !stopped_by_jog))) {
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
          core::to_string(state));
    }
    waiting_in = state;
    if (state == SupervisorState::kFault && (stop_requested || plant_ends)) {
      exit_code = 1;
      break;
    }
    if (options.plant && options.plant->failed()) {
      spdlog::error("the simulated crane failed");
      exit_code = 1;
      break;
    }
    if (stop_requested && static_cast<double>(now - stop_requested_ns) * 1e-9 > stop_limit_s) {
      spdlog::error("the stop did not complete within {:.0f} s (state {})", stop_limit_s,
                    core::to_string(state));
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

  const LoopPublic loop = threads.loop_public();
  spdlog::info("final state {} ({}), drive statusword 0x{:04X} ({})", core::to_string(loop.state),
               loop.reason ? loop.reason : "", loop.statusword,
               drivers::cia402::to_string(drivers::cia402::decode_state(loop.statusword)));
  print_loop_statistics(threads);
  if (options.after_run) {
    try {
      if (options.after_run(threads, trace) != 0) exit_code = 1;
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      exit_code = 1;
    }
  }
  return exit_code;
}

}  // namespace antisway::app
