// antiswayd-sim: antiswayd's own code driving the simulated crane in real time.
//
//   antiswayd-sim --config FILE [--scenario FILE] [--out DIR] [--duration S] [--control-socket P]
//
// The same run as antiswayd (daemon/app/daemon_run.hpp: commissioning, the loop and MPC threads,
// the control socket, the supervision) on the in-process bus instead of SocketCAN. crane-sim is
// stepped on the RT thread right after each tick, one physics period per SYNC the daemon sent
// (lockstep), so a late tick delays the simulated crane with it instead of changing its physics.
// With --out: DIR/trace.csv (the true plant state), DIR/metrics.json and DIR/loop_stats.json;
// plotting is a separate step (tools/plot_scenario.py --out DIR DIR, as tools/main.sh does).
// Also DIR/states.csv: the simulated time of every change of the supervisor's state, of the
// degraded flag, of the buttons' lost latch and of the inclinometer's failed latch (what a soak
// judges reactions by, on the plant's clock rather than the log's wall clock).
// --trace-stream (long runs, tools/soak.sh): the trace goes to DIR/trace.csv while the run lasts,
// through a bounded ring drained by a writer thread, instead of being kept whole in memory
// (about 80 bytes a tick: 290 MB an hour); metrics.json is then not written.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/config/config_error.hpp"
#include "daemon/app/commission_check.hpp"
#include "daemon/app/daemon_run.hpp"
#include "daemon/app/run_command_line.hpp"
#include "daemon/config/daemon_config.hpp"
#include "daemon/ctl/trace_csv.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/crane_sim/sim_scenario.hpp"
#include "tools/scenario/hoist_csv.hpp"
#include "tools/scenario/metrics.hpp"

namespace {

namespace as = antisway;

// A relative path that does not exist from here is looked up in the source tree (a development
// tool: it runs from the build tree).
std::string resolve(const std::string& path) {
  namespace fs = std::filesystem;
  if (fs::exists(path) || fs::path(path).is_absolute()) return path;
  const fs::path in_source = fs::path(ANTISWAY_SOURCE_DIR) / path;
  return fs::exists(in_source) ? in_source.string() : path;
}

// The control socket when --control-socket is not given: the configuration's path is the
// installed daemon's (/run/antisway/, made by systemd), which a development machine lacks. The
// user's runtime directory, else the output directory, else /tmp, with the user's id.
std::string default_control_socket(const std::string& out_dir) {
  namespace fs = std::filesystem;
  const char* runtime = std::getenv("XDG_RUNTIME_DIR");
  if (runtime != nullptr && *runtime != '\0' && fs::is_directory(runtime)) {
    return (fs::path(runtime) / "antiswayd-sim.sock").string();
  }
  if (!out_dir.empty()) return (fs::path(out_dir) / "antiswayd-sim.sock").string();
  return "/tmp/antiswayd-sim-" + std::to_string(::getuid()) + ".sock";
}

// The trace rows on their way to DIR/trace.csv while the run lasts: a single-producer
// single-consumer ring (the RT thread pushes, a writer thread drains every 50 ms), so the RT
// thread neither allocates nor writes. A full ring drops the row and counts it.
class TraceStream {
 public:
  explicit TraceStream(const std::string& path) : path_(path) {
    file_ = std::fopen(path.c_str(), "w");
    if (file_ == nullptr) throw std::runtime_error("cannot write " + path);
    std::fprintf(file_, "%s\n", as::ctl::kTraceCsvHeader);
    writer_ = std::thread([this] { drain_loop(); });
  }
  ~TraceStream() { close(); }
  TraceStream(const TraceStream&) = delete;
  TraceStream& operator=(const TraceStream&) = delete;

  void push(const as::ctl::TraceRow& row) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= ring_.size()) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    ring_[head % ring_.size()] = row;
    head_.store(head + 1, std::memory_order_release);
  }
  // Stops the writer after a last drain; returns the rows written.
  std::size_t close() {
    if (writer_.joinable()) {
      stop_.store(true, std::memory_order_release);
      writer_.join();
      drain();
      std::fclose(file_);
      if (dropped_.load() != 0) {
        spdlog::error("{}: {} trace rows dropped (the writer fell behind)", path_, dropped_.load());
      }
    }
    return written_;
  }
  std::uint64_t dropped() const { return dropped_.load(); }

 private:
  void drain_loop() {
    while (!stop_.load(std::memory_order_acquire)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      drain();
    }
  }
  void drain() {
    const std::size_t head = head_.load(std::memory_order_acquire);
    std::size_t tail = tail_.load(std::memory_order_relaxed);
    while (tail != head) {
      const std::size_t n = std::min(head - tail, ring_.size() - tail % ring_.size());
      text_.clear();
      as::ctl::append_trace_csv_rows(text_, {&ring_[tail % ring_.size()], n});
      std::fwrite(text_.data(), 1, text_.size(), file_);
      tail += n;
      written_ += n;
      tail_.store(tail, std::memory_order_release);
    }
    std::fflush(file_);
  }

  std::string path_;
  std::FILE* file_ = nullptr;
  std::array<as::ctl::TraceRow, std::size_t{1} << 16> ring_{};  // 65 s at 1 kHz
  std::atomic<std::size_t> head_{0}, tail_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> stop_{false};
  std::string text_;
  std::size_t written_ = 0;
  std::thread writer_;
};

// One change of what the supervision shows, on the simulated clock (DIR/states.csv).
struct StateChange {
  double t_s = 0.0;
  as::core::SupervisorState state = as::core::SupervisorState::kStartUp;
  bool degraded = false, buttons_lost = false, inclinometer_failed = false;
  bool operator==(const StateChange& o) const {
    return state == o.state && degraded == o.degraded && buttons_lost == o.buttons_lost &&
           inclinometer_failed == o.inclinometer_failed;
  }
};

// crane-sim as the daemon's plant: one poll after each tick commits the RPDO, steps the physics
// on the SYNC and sends the TPDOs that the next tick reads. Records crane-scenario's trace rows
// (the true plant state before the step and the force the drive applied for it), kept or
// streamed, and the state changes.
class SimulatedCrane final : public as::app::SimulatedPlant {
 public:
  SimulatedCrane(as::crane_sim::CraneSim& sim, std::size_t max_rows, TraceStream* stream)
      : sim_(sim), stream_(stream) {
    if (stream_ == nullptr) rows_.reserve(max_rows);
    if (stream_ == nullptr && sim_.has_hoist()) hoist_rows_.reserve(max_rows);
    changes_.reserve(kMaxChanges);
  }
  void power_on(std::int64_t now_ns) override { sim_.power_on(static_cast<std::uint64_t>(now_ns)); }
  void poll(std::int64_t now_ns) override { sim_.poll(static_cast<std::uint64_t>(now_ns)); }
  bool failed() const override { return failed_; }
  void after_tick(std::int64_t now_ns, const as::core::RtCycle& cycle) noexcept override {
    try {
      const double t = sim_.time_s();
      const as::sim::PlantState truth = sim_.plant_state();
      const double payload_vel = sim_.payload_velocity_mps();
      const std::uint64_t syncs_before = sim_.counters().syncs;
      sim_.poll(static_cast<std::uint64_t>(now_ns));
      if (sim_.counters().syncs == syncs_before) return;
      record_state(t, cycle);
      if (stream_ == nullptr && rows_.size() == rows_.capacity()) return;
      as::ctl::TraceRow row;
      row.t_s = t;
      row.w_mps = cycle.output().reference_mps;
      row.payload_vel_mps = payload_vel;
      row.cart_pos_m = truth.cart_pos_m;
      row.cart_vel_mps = truth.cart_vel_mps;
      row.theta_rad = truth.theta_rad;
      row.theta_dot_radps = truth.theta_dot_rad_s;
      row.force_N = sim_.drive().last_force_n();
      row.force_ff_N = cycle.output().force_ff_n;
      row.disturbance_N = sim_.scenario().disturbance_n(t);
      if (stream_ != nullptr) {
        stream_->push(row);
      } else {
        rows_.push_back(row);
        if (sim_.has_hoist()) {
          const auto& rope = sim_.hoist_plant().plant().state();
          hoist_rows_.push_back(as::scenario::HoistRow{rope.rope_length_m, rope.rope_speed_mps,
                                                       sim_.hoist().speed_reference_mps()});
        }
      }
    } catch (...) {
      failed_ = true;
    }
  }
  const std::vector<as::ctl::TraceRow>& rows() const { return rows_; }
  // With a hoist: the rope beside each trace row (crane-scenario's hoist.csv).
  const std::vector<as::scenario::HoistRow>& hoist_rows() const { return hoist_rows_; }
  const std::vector<StateChange>& changes() const { return changes_; }

 private:
  static constexpr std::size_t kMaxChanges = 1 << 16;
  void record_state(double t, const as::core::RtCycle& cycle) {
    const as::core::CycleHealth health = cycle.health();
    StateChange now{t, cycle.output().state, health.degraded, health.buttons_lost,
                    health.inclinometer_failed};
    if ((changes_.empty() || !(changes_.back() == now)) && changes_.size() < kMaxChanges) {
      changes_.push_back(now);
    }
  }

  as::crane_sim::CraneSim& sim_;
  TraceStream* stream_;
  std::vector<as::ctl::TraceRow> rows_;
  std::vector<as::scenario::HoistRow> hoist_rows_;
  std::vector<StateChange> changes_;
  bool failed_ = false;
};

void write_state_changes(const std::string& path, const std::vector<StateChange>& changes) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + path);
  std::fprintf(f, "t,state,degraded,buttons_lost,inclinometer_failed\n");
  for (const StateChange& c : changes) {
    std::fprintf(f, "%.4f,%s,%d,%d,%d\n", c.t_s, as::core::to_string(c.state), c.degraded ? 1 : 0,
                 c.buttons_lost ? 1 : 0, c.inclinometer_failed ? 1 : 0);
  }
  std::fclose(f);
}

// DIR/trace.csv, DIR/metrics.json and DIR/loop_stats.json (with a hoist DIR/hoist.csv): the
// simulated crane's run.
int write_outputs(const std::string& dir, const as::app::DaemonThreads& threads,
                  const SimulatedCrane& plant, double duration_s,
                  const as::crane_sim::SimScenario& sim, const as::config::DaemonConfig& config) {
  const std::vector<as::ctl::TraceRow>& rows = plant.rows();
  as::app::write_loop_stats_json(dir, threads, config.controller.scheme.pid.period_s);
  std::vector<as::ctl::TraceRow> trace;
  for (const auto& r : rows) {
    if (r.t_s < duration_s - 1e-9) trace.push_back(r);
  }
  as::ctl::write_trace_csv(dir + "/trace.csv", trace);
  as::scenario::write_hoist_csv(dir, trace, plant.hoist_rows());
  const as::scenario::MetricWindows w =
      as::scenario::metric_windows(sim, config.controller.reference_speed_mps, duration_s);
  const as::scenario::Metrics m = as::scenario::compute_metrics(trace, w, threads.solve_times_us());
  as::scenario::write_metrics_json(dir + "/metrics.json", m);
  spdlog::info("wrote {}/trace.csv ({} rows) and {}/metrics.json", dir, trace.size(), dir);
  return 0;
}

int run(const as::app::RunCommandLine& opt, const std::string& scenario_path, bool commission_only,
        bool trace_stream, bool wait_for_reset) {
  if (trace_stream && opt.out_dir.empty()) {
    spdlog::error("--trace-stream needs --out DIR (the trace goes to DIR/trace.csv)");
    return 2;
  }
  as::config::DaemonConfig config;
  try {
    config = as::config::load_daemon_config(opt.config_path);
  } catch (const as::config::ConfigError& e) {
    as::app::print_config_error("antiswayd-sim", opt.config_path, e);
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(config.logging.level));
  const std::string path = resolve(scenario_path);
  as::crane_sim::SimScenario scenario;
  try {
    scenario = as::crane_sim::load_sim_scenario(path);
  } catch (const as::config::ConfigError& e) {
    as::app::print_config_error("antiswayd-sim", path, e);
    return 2;
  }
  if (!config.can.drive.write_cycle_period &&
      std::abs(scenario.period_s - config.can.sync_period_s) > 1e-9) {
    // crane-sim steps its physics by the drive's 0x1006, or else by the scenario's period: with
    // neither at the SYNC period the plant would run slow or fast against the controller.
    spdlog::error(
        "drive.write_cycle_period is false and {}'s timing.period_s = {} s differs from "
        "can.sync_period_s = {} s: the simulated crane would step {} s per SYNC. Set "
        "timing.period_s to the SYNC period or drive.write_cycle_period: true",
        path, scenario.period_s, config.can.sync_period_s, scenario.period_s);
    return 2;
  }
  as::drivers::InprocBus inproc;
  inproc.set_clock(as::drivers::InprocBus::monotonic_clock());  // the loop's clock, as on SocketCAN
  std::unique_ptr<as::drivers::InprocBus::Endpoint> bus = inproc.attach("daemon", 1 << 14);
  std::unique_ptr<as::drivers::InprocBus::Endpoint> sim_endpoint =
      inproc.attach("crane-sim", 1 << 14);
  as::crane_sim::CraneSim sim(*sim_endpoint, scenario, as::crane_sim::Stepping::kLockstep);
  // A tick that comes late steps the plant through the periods it missed, as the loop catches
  // them up (rt.catch_up_late_ticks): the plant keeps the wall clock's time.
  sim.set_catch_up_on_sync(config.rt.catch_up_late_ticks);
  spdlog::info("simulating the crane of {} on the in-process bus (lockstep on SYNC)", path);

  const double pid_period_s = config.controller.scheme.pid.period_s;
  // Without --duration the run is the scenario's (its scenario.duration_s), then the stop.
  const double run_s = opt.duration_s.value_or(scenario.duration_s);
  if (!opt.duration_s) {
    spdlog::info("running the scenario's {:g} s (scenario.duration_s of {}), then stopping", run_s,
                 path);
  }
  // Room for the run plus the controlled stop after it.
  std::unique_ptr<TraceStream> stream;
  if (trace_stream && !commission_only) {
    std::filesystem::create_directories(opt.out_dir);
    stream = std::make_unique<TraceStream>(opt.out_dir + "/trace.csv");
  }
  SimulatedCrane plant(
      sim,
      static_cast<std::size_t>((run_s + config.safety.stop_max_duration_s + 10.0) / pid_period_s),
      stream.get());
  if (commission_only) {
    as::app::CommissionCheckOptions check;
    check.plant = &plant;
    const as::app::CommissionCheckResult result =
        as::app::run_commission_check(config, *bus, check);
    as::app::print_commission_check(result, stdout);
    return result.all_read_back() ? 0 : 1;
  }
  as::app::RunOptions run;
  run.duration_s = run_s;
  run.control_socket =
      opt.control_socket.empty() ? default_control_socket(opt.out_dir) : opt.control_socket;
  if (!opt.out_dir.empty()) std::filesystem::create_directories(opt.out_dir);
  std::printf("antiswayd-sim: control socket %s (antiswayctl --socket %s status)\n",
              run.control_socket.c_str(), run.control_socket.c_str());
  std::fflush(stdout);
  run.interface_name = "inproc";
  run.plant = &plant;
  run.plant_ends_at_fault = !wait_for_reset;
  if (!opt.out_dir.empty()) {
    run.after_run = [&](const as::app::DaemonThreads& threads, const as::app::TraceRing&) {
      spdlog::info(
          "crane-sim: {} physics steps for {} SYNCs, {} of them caught up after late SYNCs",
          sim.counters().steps, sim.counters().syncs, sim.counters().catch_up_steps);
      write_state_changes(opt.out_dir + "/states.csv", plant.changes());
      if (stream) {
        as::app::write_loop_stats_json(opt.out_dir, threads, pid_period_s);
        const std::size_t rows = stream->close();
        spdlog::info("wrote {}/trace.csv ({} rows, streamed; no metrics.json)", opt.out_dir, rows);
        return stream->dropped() == 0 ? 0 : 1;
      }
      return write_outputs(opt.out_dir, threads, plant, run_s, scenario, config);
    };
  }
  return as::app::run_daemon(config, *bus, run);
}

}  // namespace

int main(int argc, char** argv) {
  as::app::use_stderr_logger();
  as::app::RunCommandLine opt;
  std::string scenario_path = "config/sim/paper.yaml";
  CLI::App app{
      "antiswayd-sim: antiswayd's code driving the simulated crane (crane-sim) in real "
      "time on the in-process bus",
      "antiswayd-sim"};
  app.set_version_flag("--version", "antiswayd-sim (antisway development tools)");
  opt.add_to(app, "DIR/trace.csv, DIR/metrics.json and DIR/loop_stats.json");
  app.add_option("--scenario", scenario_path, "crane-sim scenario")->capture_default_str();
  bool commission_only = false;
  app.add_flag("--commission-only", commission_only,
               "antiswayd's --commission-only against the simulated crane");
  bool trace_stream = false;
  app.add_flag("--trace-stream", trace_stream,
               "write DIR/trace.csv while running instead of keeping the trace in memory (long "
               "runs; no metrics.json)");
  bool wait_for_reset = false;
  app.add_flag("--wait-for-reset", wait_for_reset,
               "in fault (or stopped unasked) wait for antiswayctl fault-reset as antiswayd does, "
               "instead of ending the run");
  if (const auto code = as::app::parse_command_line(app, argc, argv)) return *code;
  opt.finish();
  return as::app::run_guarded(
      [&] { return run(opt, scenario_path, commission_only, trace_stream, wait_for_reset); });
}
