#include "daemon/ctl/control_request.hpp"

#include <charconv>
#include <cmath>
#include <variant>

namespace antisway::ctl {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// What an operator typed, quoted back in an error: control bytes would garble a terminal.
std::string printable(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 40)) {
    out += (static_cast<unsigned char>(c) >= 0x20 && c != 0x7F) ? c : '?';
  }
  if (s.size() > 40) out += "...";
  return out;
}

}  // namespace

RequestFraming frame_request(std::string_view received, std::size_t max_request_bytes) {
  const std::size_t newline = received.find('\n');
  if (newline != std::string_view::npos && newline <= max_request_bytes) {
    return {RequestFraming::Kind::kLine, newline};
  }
  if (received.size() > max_request_bytes) return {RequestFraming::Kind::kTooLong, 0};
  return {RequestFraming::Kind::kIncomplete, 0};
}

std::string request_too_long_reply(std::size_t max_request_bytes) {
  return "error: request longer than " + std::to_string(max_request_bytes) + " bytes; " +
         kControlCommands + "\n";
}

ControlRequest parse_control_request(std::string_view line, double max_trace_seconds,
                                     const JogLimits& jog_limits) {
  ControlRequest r;
  const std::string_view request = trim(line);
  const std::size_t space = request.find_first_of(" \t");
  const std::string_view command = request.substr(0, space);
  const std::string_view argument =
      space == std::string_view::npos ? std::string_view() : trim(request.substr(space + 1));
  r.command = std::string(command);
  if (command == "status" && argument.empty()) {
    r.kind = ControlRequest::Kind::kStatus;
  } else if (command == "trace") {
    double seconds = 0;
    const auto [end, ec] =
        std::from_chars(argument.data(), argument.data() + argument.size(), seconds);
    if (argument.empty() || ec != std::errc() || end != argument.data() + argument.size() ||
        !std::isfinite(seconds) || seconds <= 0 || seconds > max_trace_seconds) {
      r.error_reply = "error: trace needs a duration in seconds, 0 < SECONDS <= " +
                      std::to_string(static_cast<long>(max_trace_seconds)) + ", got '" +
                      printable(argument) + "'\n";
    } else {
      r.kind = ControlRequest::Kind::kTrace;
      r.trace_seconds = seconds;
    }
  } else if (command == "fault-reset" && argument.empty()) {
    r.kind = ControlRequest::Kind::kFaultReset;
  } else if (command == "jog") {
    auto parsed = parse_jog_arguments(argument, jog_limits);
    if (const std::string* error = std::get_if<std::string>(&parsed)) {
      r.error_reply = "error: " + *error + "\n";
    } else {
      r.kind = ControlRequest::Kind::kJog;
      r.jog = std::get<JogCommand>(std::move(parsed));
    }
  } else if (command == "status" || command == "fault-reset") {
    r.error_reply =
        "error: " + std::string(command) + " takes no argument; " + kControlCommands + "\n";
  } else if (command.empty()) {
    r.error_reply = std::string("error: empty request; ") + kControlCommands + "\n";
  } else {
    r.error_reply =
        "error: unknown command '" + printable(command) + "'; " + kControlCommands + "\n";
  }
  return r;
}

}  // namespace antisway::ctl
