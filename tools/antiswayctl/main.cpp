// antiswayctl: talks to antiswayd over its control socket.
//   antiswayctl [--socket PATH] [--timeout SECONDS] status [--json]
//   antiswayctl [--socket PATH] [--timeout SECONDS] trace --seconds N [--out FILE.csv]
//   antiswayctl [--socket PATH] [--timeout SECONDS] fault-reset
// Exit status: 0 success, 1 the daemon refused or could not be reached, 2 usage error.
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

constexpr const char* kUsage =
    "usage: antiswayctl [--socket PATH] [--timeout SECONDS] COMMAND\n"
    "commands:\n"
    "  status [--json]                 supervisor state, faults, loop statistics, MPC, bus, nodes\n"
    "  trace --seconds N [--out FILE]  the last N seconds of the trace as CSV (default: stdout)\n"
    "  fault-reset                     reset a latched fault (operator acknowledgement)\n"
    "options:\n"
    "  --socket PATH     control socket (default $ANTISWAYD_SOCKET or "
    "/run/antisway/antiswayd.sock)\n"
    "  --timeout SECONDS how long to wait for the daemon (default 5)\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double parse_positive_seconds(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value) || value <= 0) {
    throw UsageError(option + " needs a positive number of seconds, got '" + text + "'");
  }
  return value;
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
  std::string socket_path = antisway::ctl::kDefaultSocketPath;
  if (const char* env = std::getenv("ANTISWAYD_SOCKET"); env != nullptr && *env != '\0') {
    socket_path = env;
  }
  double timeout_s = 5.0;
  std::vector<std::string> args(argv + 1, argv + argc);
  std::size_t i = 0;
  auto value_of = [&](const std::string& option) -> std::string {
    if (i + 1 >= args.size()) throw UsageError(option + " needs a value");
    return args[++i];
  };
  for (; i < args.size() && args[i].starts_with("-"); ++i) {
    if (args[i] == "--socket") {
      socket_path = value_of("--socket");
    } else if (args[i] == "--timeout") {
      timeout_s = parse_positive_seconds("--timeout", value_of("--timeout"));
    } else if (args[i] == "--help" || args[i] == "-h") {
      std::cout << kUsage;
      return 0;
    } else {
      throw UsageError("unknown option '" + args[i] + "'");
    }
  }
  if (i >= args.size()) throw UsageError("no command given");
  const std::string command = args[i++];
  const auto timeout =
      std::chrono::milliseconds(static_cast<long long>(std::ceil(timeout_s * 1000.0)));

  if (command == "status") {
    bool json = false;
    for (; i < args.size(); ++i) {
      if (args[i] == "--json") {
        json = true;
      } else {
        throw UsageError("status: unknown argument '" + args[i] + "'");
      }
    }
    const std::string reply = control_request(socket_path, "status", timeout);
    if (is_error_reply(reply)) return daemon_refused(reply);
    if (json) {
      std::cout << reply;
    } else {
      std::cout << antisway::ctl::to_text(antisway::ctl::parse_status_json(reply));
    }
    return 0;
  }

  if (command == "trace") {
    std::string seconds_text;
    std::string out_path;
    for (; i < args.size(); ++i) {
      if (args[i] == "--seconds") {
        seconds_text = value_of("--seconds");
      } else if (args[i] == "--out") {
        out_path = value_of("--out");
      } else {
        throw UsageError("trace: unknown argument '" + args[i] + "'");
      }
    }
    if (seconds_text.empty()) throw UsageError("trace needs --seconds N");
    parse_positive_seconds("--seconds", seconds_text);
    const std::string reply = control_request(socket_path, "trace " + seconds_text, timeout);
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

  if (command == "fault-reset") {
    if (i < args.size()) throw UsageError("fault-reset takes no argument");
    const std::string reply = control_request(socket_path, "fault-reset", timeout);
    if (is_error_reply(reply)) return daemon_refused(reply);
    std::cout << reply;
    return 0;
  }

  throw UsageError("unknown command '" + command + "'");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "antiswayctl: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const ControlConnectionError& e) {
    std::cerr << "antiswayctl: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "antiswayctl: " << e.what() << "\n";
    return 1;
  }
}
