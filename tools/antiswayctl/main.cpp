// antiswayctl: talks to antiswayd over its control socket.
//   antiswayctl [--socket PATH] [--timeout SECONDS] status [--json]
//   antiswayctl [--socket PATH] [--timeout SECONDS] trace --seconds N [--out FILE.csv]
//   antiswayctl [--socket PATH] [--timeout SECONDS] fault-reset
//   antiswayctl [--socket PATH] jog --axis trolley --speed M_PER_S --distance M [--yes]
//               [--observed as-told|other-way]
// (CLI11; --socket and --timeout also after the command.)
// Exit status: 0 success, 1 the daemon refused or could not be reached, 2 usage error.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "daemon/ctl/control_client.hpp"
#include "daemon/ctl/jog_text.hpp"
#include "daemon/ctl/status.hpp"

namespace {

using antisway::ctl::control_request;
using antisway::ctl::ControlConnectionError;
using antisway::ctl::is_error_reply;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void check_positive_seconds(const std::string& option, double value) {
  if (!std::isfinite(value) || value <= 0) {
    throw UsageError(option + " needs a positive number of seconds");
  }
}

// Prints an "error: ..." reply from the daemon and returns the exit status.
int daemon_refused(std::string_view reply) {
  std::string text(reply);
  while (!text.empty() && text.back() == '\n') text.pop_back();
  std::cerr << "antiswayctl: antiswayd: " << text.substr(std::strlen("error: ")) << "\n";
  return 1;
}

std::size_t count_lines(std::string_view text) {
  std::size_t n = 0;
  for (const char c : text) n += c == '\n';
  return n;
}

// The operator's yes (to start) or answer (which way the trolley went), from the terminal.
std::string ask(const std::string& question) {
  std::cout << question << std::flush;
  std::string answer;
  std::getline(std::cin, answer);
  return answer;
}

struct JogOptions {
  std::string axis;
  double speed_mps = 0.0;
  double distance_m = 0.0;
  bool yes = false;
  std::string observed;  // "", "as-told", "other-way"
};

// Starts the jog, follows it in the status until it is over, prints what it found.
int jog(const std::string& socket_path, std::chrono::milliseconds timeout, const JogOptions& o) {
  const bool terminal = isatty(STDIN_FILENO) != 0;
  const char* way = o.speed_mps < 0 ? "backward" : "forward";
  char plan[200];
  std::snprintf(plan, sizeof plan,
                "The %s will move %.3f m %s at %.3f m/s with anti-sway OFF, the drive enabled.",
                o.axis.c_str(), o.distance_m, way, std::abs(o.speed_mps));
  if (!o.yes) {
    if (!terminal) {
      throw UsageError(
          "jog needs the operator's confirmation: run it at a terminal, or pass --yes");
    }
    std::cout << plan << "\n";
    if (ask("Is the travel path clear and the emergency stop at hand? Type 'yes' to start: ") !=
        "yes") {
      std::cerr << "antiswayctl: jog not started\n";
      return 1;
    }
  }
  char request[128];
  std::snprintf(request, sizeof request, "jog %s %.17g %.17g", o.axis.c_str(), o.speed_mps,
                o.distance_m);
  const std::string reply = control_request(socket_path, request, timeout);
  if (is_error_reply(reply)) return daemon_refused(reply);
  std::cout << reply;
  unsigned id = 0;
  if (std::sscanf(reply.c_str(), "ok: jog %u", &id) != 1) {
    throw std::runtime_error("unexpected answer to jog: " + reply);
  }
  // The jog's own limits end it well within this (motion, settling, the drive's quick stop).
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30) +
                       std::chrono::milliseconds(
                           static_cast<long long>(2000.0 * o.distance_m / std::abs(o.speed_mps)));
  antisway::ctl::JogStatus status;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::string answer = control_request(socket_path, "status", timeout);
    if (is_error_reply(answer)) return daemon_refused(answer);
    status = antisway::ctl::parse_status_json(answer).jog;
    if (status.id == id && antisway::ctl::jog_finished(status)) break;
    if (status.id != id) throw std::runtime_error("another jog replaced this one");
    if (std::chrono::steady_clock::now() > give_up) {
      throw std::runtime_error("the jog did not end in time; see antiswayctl status");
    }
  }
  std::optional<bool> moved_as_told;
  if (o.observed == "as-told") moved_as_told = true;
  if (o.observed == "other-way") moved_as_told = false;
  if (!moved_as_told && terminal && status.phase.view() == "done") {
    const std::string a =
        ask(std::string("Did the ") + o.axis + " move " + way +
            ", the way it was told (the forward button's way is +x)? [y/n, anything else: "
            "don't know] ");
    if (a == "y" || a == "yes") moved_as_told = true;
    if (a == "n" || a == "no") moved_as_told = false;
  }
  std::cout << antisway::ctl::jog_text(status, moved_as_told);
  return status.phase.view() == "done" ? 0 : 1;
}

int run(int argc, char** argv) {
  CLI::App app{"antiswayctl: talks to antiswayd over its control socket", "antiswayctl"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("antiswayctl ") + ANTISWAY_VERSION);
  std::string socket_path = antisway::ctl::kDefaultSocketPath;
  if (const char* env = std::getenv("ANTISWAYD_SOCKET"); env != nullptr && *env != '\0') {
    socket_path = env;
  }
  double timeout_s = 5.0;
  // Global options, before or after the command (the commands fall through to them).
  app.add_option("--socket", socket_path,
                 "control socket (default $ANTISWAYD_SOCKET or /run/antisway/antiswayd.sock)");
  app.add_option("--timeout", timeout_s, "how long to wait for the daemon, s (default 5)");
  bool json = false;
  CLI::App* status =
      app.add_subcommand("status", "supervisor state, faults, loop statistics, MPC, bus, nodes");
  status->add_flag("--json", json, "the daemon's JSON as it came");
  double trace_s = 0.0;
  std::string out_path;
  CLI::App* trace = app.add_subcommand("trace", "the last N seconds of the trace as CSV");
  trace->add_option("--seconds", trace_s, "how many seconds")->required();
  trace->add_option("--out", out_path, "file to write (default: stdout)");
  CLI::App* fault_reset =
      app.add_subcommand("fault-reset", "reset a latched fault (operator acknowledgement)");
  JogOptions jog_options;
  CLI::App* jog_command = app.add_subcommand(
      "jog", "bring-up: a short move with anti-sway off that checks the feedback's signs");
  jog_command->add_option("--axis", jog_options.axis, "the axis: trolley")
      ->required()
      ->check(CLI::IsMember({"trolley"}));
  jog_command->add_option("--speed", jog_options.speed_mps, "m/s, > 0 forward (+x), < 0 backward")
      ->required();
  jog_command->add_option("--distance", jog_options.distance_m, "m (> 0)")->required();
  jog_command->add_flag("--yes", jog_options.yes, "no confirmation prompt (scripts)");
  jog_command
      ->add_option("--observed", jog_options.observed,
                   "which way the axis went: as-told or other-way (else asked, or both cases)")
      ->check(CLI::IsMember({"as-told", "other-way"}));
  for (CLI::App* sub : {status, trace, fault_reset, jog_command}) sub->fallthrough();
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11 calls a misspelt command a missing one: name it.
    for (int i = 1; i < argc; ++i) {
      const std::string_view arg = argv[i];
      if (arg == "--socket" || arg == "--timeout") {
        ++i;
      } else if (!arg.starts_with("-")) {
        if (arg != "status" && arg != "trace" && arg != "fault-reset" && arg != "jog") {
          throw UsageError("unknown command '" + std::string(arg) +
                           "' (commands: status, trace, fault-reset, jog)");
        }
        break;
      }
    }
    throw UsageError(e.what());
  }
  check_positive_seconds("--timeout", timeout_s);
  const auto timeout =
      std::chrono::milliseconds(static_cast<long long>(std::ceil(timeout_s * 1000.0)));

  if (status->parsed()) {
    const std::string reply = control_request(socket_path, "status", timeout);
    if (is_error_reply(reply)) return daemon_refused(reply);
    if (json) {
      std::cout << reply;
    } else {
      std::cout << antisway::ctl::to_text(antisway::ctl::parse_status_json(reply));
    }
    return 0;
  }

  if (trace->parsed()) {
    check_positive_seconds("--seconds", trace_s);
    char seconds_text[64];
    std::snprintf(seconds_text, sizeof seconds_text, "%.17g", trace_s);
    const std::string reply =
        control_request(socket_path, std::string("trace ") + seconds_text, timeout);
    if (is_error_reply(reply)) return daemon_refused(reply);
    if (out_path.empty() || out_path == "-") {
      std::cout << reply;
      return 0;
    }
    std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + out_path + ": " + std::strerror(errno));
    out << reply;
    out.close();
    if (!out) throw std::runtime_error("error writing " + out_path);
    const std::size_t lines = count_lines(reply);
    std::cerr << "antiswayctl: wrote " << (lines > 0 ? lines - 1 : 0) << " rows to " << out_path
              << "\n";
    return 0;
  }

  if (jog_command->parsed()) {
    if (!std::isfinite(jog_options.speed_mps) || jog_options.speed_mps == 0.0) {
      throw UsageError("--speed needs a non-zero speed in m/s (< 0: backward)");
    }
    if (!std::isfinite(jog_options.distance_m) || jog_options.distance_m <= 0.0) {
      throw UsageError("--distance needs a positive distance in m");
    }
    return jog(socket_path, timeout, jog_options);
  }

  const std::string reply = control_request(socket_path, "fault-reset", timeout);
  if (is_error_reply(reply)) return daemon_refused(reply);
  std::cout << reply;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "antiswayctl: " << e.what()
              << "\n(antiswayctl --help: the commands and options)\n";
    return 2;
  } catch (const ControlConnectionError& e) {
    std::cerr << "antiswayctl: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "antiswayctl: " << e.what() << "\n";
    return 1;
  }
}
