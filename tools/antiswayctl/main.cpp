// antiswayctl: talks to antiswayd over its control socket.
//   antiswayctl [--socket PATH] [--timeout SECONDS] status [--json]
//   antiswayctl [--socket PATH] [--timeout SECONDS] trace --seconds N [--out FILE.csv]
//   antiswayctl [--socket PATH] [--timeout SECONDS] fault-reset
// (CLI11; --socket and --timeout also after the command.)
// Exit status: 0 success, 1 the daemon refused or could not be reached, 2 usage error.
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
#include <vector>

#include "daemon/ctl/control_client.hpp"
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
  for (CLI::App* sub : {status, trace, fault_reset}) sub->fallthrough();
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
        if (arg != "status" && arg != "trace" && arg != "fault-reset") {
          throw UsageError("unknown command '" + std::string(arg) +
                           "' (commands: status, trace, fault-reset)");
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
