#pragma once

#include <optional>
#include <string>

#include "daemon/config/can_config.hpp"
#include "daemon/config/controller_config.hpp"

namespace antisway::config {

// Threads and their real-time settings (README, "antiswayd: the daemon").
struct RtConfig {
  int loop_priority = 80;  // SCHED_FIFO priority of the 1 kHz loop
  int mpc_priority = 70;   // of the MPC thread (below the loop)
  int loop_cpu = 1;        // CPU the loop is pinned to (-1: not pinned)
  int mpc_cpu = 0;
  bool lock_memory = true;       // mlockall and pre-faulted stacks
  int overrun_fault_count = 20;  // this many overruns within overrun_window_s is a fault
  // A late tick catches up the periods it missed (core::RtCycleConfig::catch_up_late_ticks); off
  // only against a plant that steps once per SYNC however late it comes (crane-sim in lockstep).
  bool catch_up_late_ticks = true;
  double overrun_window_s = 1.0;
};

struct SafetyConfig {
  int max_plan_age_periods = 3;  // MPC periods a plan may be late before a controlled stop
  double ipopt_deadline_s =
      0.020;  // an Ipopt solve slower than this is discarded (shifted plan used)
  double stop_max_duration_s = 10.0;  // a controlled stop longer than this ends in quick stop
  // The drive's CiA 402 sequences, in seconds whatever the cycle (each names, when it runs out,
  // the state it waited for and the statusword last seen):
  double enable_timeout_s = 2.0;       // the whole enable sequence, fault resets included
  double enable_step_timeout_s = 1.0;  // each state on the way must give way to the next
  double fault_reset_low_s = 0.01;     // controlword bit 7 low at least this before each edge
  double fault_reset_timeout_s = 0.5;  // bit 7 held high until the drive leaves Fault, at most this
  int fault_reset_attempts = 3;        // reset edges before the fault counts as persisting
  double quick_stop_timeout_s = 5.0;   // a stop's quick stop at most this long, then voltage off
  double disable_timeout_s = 1.0;  // disable voltage: the drive shows it within this, else fault
  double at_rest_sway_deg = 2.0;   // sway amplitude below which a stopped load counts as at rest
  double at_rest_velocity_mps = 0.01;  // cart speed below which it counts as at rest
  // Inclinometer silent, frozen or out of range: "zv_open_loop" (the operator finishes the
  // motion on the ZV-shaped open-loop reference, degraded) or "controlled_stop".
  bool inclinometer_fault_stops = false;
  double degraded_acceleration_mps2 = 1.5;   // ramp of the open-loop fallback's reference
  double inclinometer_frozen_after_s = 0.2;  // unchanged this long while the cart accelerates
  double inclinometer_frozen_velocity_change_mps = 0.1;
  double fault_quick_stop_timeout_s = 5.0;  // fault with the drive enabled: quick stop this long
  double bus_recovery_first_s = 0.1;        // bus-off: first recovery attempt, then doubling
  double bus_recovery_max_s = 5.0;          // ... up to this interval
  // The measured cart speed beyond limits.cart_velocity_*_mps by more than this, for longer than
  // overspeed_hold_s, is a fault (the drive's quick stop), whatever the scheme or mode.
  double overspeed_margin_mps = 0.1;
  double overspeed_hold_s = 0.005;
  // The drive enabled and no TPDO1 from it for this long, and for as many SYNCs, is a fault (the
  // drive's quick stop by RPDO1, which a drive with a dead transmitter still obeys), well before
  // its heartbeat consumer notices. 0: off (the heartbeat alone). Not given: 20 SYNC periods
  // (RtCycleConfig's default), 20 ms at the 1 ms cycle.
  std::optional<double> drive_feedback_stale_s;
};

struct LoggingConfig {
  std::string level = "info";  // trace, debug, info, warn, error
};

struct TraceConfig {
  double ring_seconds = 120.0;  // how far back `antiswayctl trace` can reach
};

struct ControlSocketConfig {
  std::string path = "/run/antisway/antiswayd.sock";
  std::string group = "antisway";  // the socket is 0660 for this group
};

// The daemon's single configuration file.
struct DaemonConfig {
  ControllerConfig controller;
  CanConfig can;
  RtConfig rt;
  SafetyConfig safety;
  LoggingConfig logging;
  TraceConfig trace;
  ControlSocketConfig control;
};

// Loads and cross-checks a daemon configuration; throws ConfigError listing every issue.
DaemonConfig load_daemon_config(const std::string& path);

// The top-level sections only the daemon has (can, drive, ..., control), and a reader of them
// for another program's file (crane-scenario reading the daemon's own file checks them too).
inline constexpr const char* kDaemonOnlySections[] = {
    "can", "drive", "inclinometer", "buttons", "rt", "safety", "logging", "trace", "control"};
void read_daemon_sections(Section& root, DaemonConfig& c);

// What a configuration implies, for `antiswayd --check-config`: pendulum period, discrete model
// poles, bus load at the configured bit rate, MPC budget (measured solves against the period).
std::string describe_daemon_config(const DaemonConfig& c);

}  // namespace antisway::config
