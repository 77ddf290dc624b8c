// antiswayd: the anti-sway crane controller daemon, on SocketCAN.
//
//   antiswayd --config FILE [--check-config | --commission-only]
//   antiswayd --config FILE [--out DIR] [--duration S] [--control-socket PATH]
//
// Order of start-up: configuration, the SocketCAN bus, SDO commissioning of every node with the
// blocking client (before any thread starts), then the RT loop, MPC and logging threads
// (daemon/app/daemon_threads.hpp) while the main thread handles signals (signalfd), the control
// socket and sd_notify (daemon/app/daemon_run.hpp). SIGTERM/SIGINT: a controlled stop (reference 0
// through the anti-sway scheme until cart and sway are at rest, then the drive disabled), then
// exit 0. The simulated crane is another program: antiswayd-sim (tools/antiswayd_sim).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "common/config/config_error.hpp"
#include "daemon/app/commission_check.hpp"
#include "daemon/app/daemon_run.hpp"
#include "daemon/app/run_command_line.hpp"
#include "daemon/config/daemon_config.hpp"
#include "drivers/can/socketcan_bus.hpp"

#ifndef ANTISWAY_VERSION
#define ANTISWAY_VERSION "unknown"
#endif

namespace {

namespace as = antisway;

int run(const as::app::RunCommandLine& opt, bool check_config, bool commission_only) {
  as::config::DaemonConfig config;
  try {
    config = as::config::load_daemon_config(opt.config_path);
  } catch (const as::config::ConfigError& e) {
    as::app::print_config_error("antiswayd", opt.config_path, e);
    return 2;
  }
  if (check_config) {
    std::fputs(as::config::describe_daemon_config(config).c_str(), stdout);
    return 0;
  }
  spdlog::set_level(spdlog::level::from_str(config.logging.level));
  // Frames carry the kernel's receive time converted to the loop's CLOCK_MONOTONIC (the
  // default; drivers/can/rx_clock.hpp), so a frame the loop drains late is judged by its age.
  as::drivers::SocketCanBus bus(config.can.interface);
  spdlog::info("on SocketCAN interface {}", config.can.interface);
  if (commission_only) {
    const as::app::CommissionCheckResult result =
        as::app::run_commission_check(config, bus, as::app::CommissionCheckOptions{});
    as::app::print_commission_check(result, stdout);
    return result.all_read_back() ? 0 : 1;
  }

  as::app::RunOptions run;
  run.duration_s = opt.duration_s;
  run.control_socket = opt.control_socket;
  run.interface_name = config.can.interface;
  if (!opt.out_dir.empty()) {
    run.after_run = [&](const as::app::DaemonThreads&, const as::app::TraceRing& trace) {
      as::app::write_estimate_trace(opt.out_dir, trace, opt.duration_s);
      return 0;
    };
  }
  return as::app::run_daemon(config, bus, run);
}

}  // namespace

int main(int argc, char** argv) {
  as::app::use_stderr_logger();
  as::app::RunCommandLine opt;
  bool check_config = false;
  bool commission_only = false;
  bool simulate = false;
  CLI::App app{"antiswayd: the anti-sway crane controller daemon (CANopen on SocketCAN)",
               "antiswayd"};
  app.set_version_flag("--version", std::string("antiswayd ") + ANTISWAY_VERSION);
  opt.add_to(app, "write DIR/trace.csv of the loop's state estimate at the end");
  app.add_flag("--check-config", check_config,
               "report every error (file:line:column: key: message) and exit 2, or print what "
               "the configuration implies and exit 0");
  app.add_flag("--commission-only", commission_only,
               "commission every node, read back what was written, print the identities, the "
               "drive's limits and the measured bus load, leave the drive disabled and exit "
               "(0: all read back as written)");
  // The simulated crane moved to its own program; say so instead of "unknown option".
  app.add_flag("--simulate", simulate, "moved: run antiswayd-sim instead")->group("");
  if (const auto code = as::app::parse_command_line(app, argc, argv)) return *code;
  opt.finish();
  if (simulate) {
    std::fputs(
        "antiswayd: --simulate moved to its own program: antiswayd-sim --config FILE "
        "[--scenario FILE] [--out DIR] [--duration S]\n",
        stderr);
    return 2;
  }
  return as::app::run_guarded([&] { return run(opt, check_config, commission_only); });
}
