// One run of the daemon on a given bus: commissioning, the loop and MPC threads, the control
// socket, systemd notification and the main thread's supervision until the stop. `antiswayd`
// calls it on SocketCAN; `antiswayd-sim` (tools/antiswayd_sim) on the in-process bus with the
// simulated crane as the plant. Nothing here knows the simulator: a plant is an interface.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "daemon/app/daemon_threads.hpp"
#include "daemon/config/daemon_config.hpp"
#include "drivers/can/can_bus.hpp"

namespace antisway::app {

// A plant on the other side of an in-process bus: powered on before commissioning, polled while
// the SDO client waits, then driven by the loop thread after each tick (TickObserver).
class SimulatedPlant : public TickObserver {
 public:
  virtual void power_on(std::int64_t now_ns) = 0;
  virtual void poll(std::int64_t now_ns) = 0;
  virtual bool failed() const = 0;
};

struct RunOptions {
  std::optional<double> duration_s;  // loop time, then a controlled stop as on SIGTERM
  std::string control_socket;        // instead of control.socket when not empty
  std::string interface_name;        // for the status
  // With a plant: overruns do not fault (the plant advances one period per SYNC, late ticks
  // cannot endanger it), and the run ends once the crane is stopped or faulted.
  SimulatedPlant* plant = nullptr;
  // With a plant and this false, a fault or an unrequested stop waits for `antiswayctl
  // fault-reset` as antiswayd does instead of ending the run (antiswayd-sim --wait-for-reset,
  // the soak's operator).
  bool plant_ends_at_fault = true;
  // Called after the threads have joined (the loop's statistics are final); its non-zero result
  // becomes the exit code. The trace ring holds the loop's state estimate.
  std::function<int(const DaemonThreads&, const TraceRing&)> after_run;
};

// Returns the process exit code: 0 after a requested stop that completed, 1 on a fault, a failed
// commissioning or a stop that did not complete.
int run_daemon(const config::DaemonConfig& config, drivers::CanBus& bus, const RunOptions& options);

// DIR/loop_stats.json: the loop's histograms (non-empty bins as [lower_ns, upper_ns, count]; the
// overflow bin's upper bound is -1), its percentiles, overruns, page faults and resident memory,
// for tools/perf/rt_vs_cyclictest.sh. Throws std::runtime_error naming the file.
void write_loop_stats_json(const std::string& dir, const DaemonThreads& threads, double period_s);

// DIR/trace.csv of the ring's rows (the loop's state estimate), in the columns of antiswayctl
// trace and crane-scenario; rows at or after duration_s are left out. Throws std::runtime_error.
void write_estimate_trace(const std::string& dir, const TraceRing& ring,
                          std::optional<double> duration_s);

}  // namespace antisway::app
