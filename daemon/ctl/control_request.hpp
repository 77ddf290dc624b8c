// The control socket's request reader, without the socket: where a request line ends in the
// bytes a client sent so far, and what the line asks for. Pure (no I/O, no clock), so the server
// and the fuzz target (tests/fuzz/fuzz_control_request.cpp) run the same code.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "daemon/ctl/jog_request.hpp"

namespace antisway::ctl {

inline constexpr const char* kControlCommands =
    "commands: status, trace SECONDS, fault-reset, jog AXIS SPEED DISTANCE";

// The bytes received so far from one client, judged after each read.
struct RequestFraming {
  enum class Kind {
    kIncomplete,  // no newline yet and still within the limit: read on
    kLine,        // a newline within max_request_bytes: the request is bytes [0, line_bytes)
    kTooLong,     // more than max_request_bytes without a newline within them
  };
  Kind kind = Kind::kIncomplete;
  std::size_t line_bytes = 0;
};
RequestFraming frame_request(std::string_view received, std::size_t max_request_bytes);

// The reply to a request longer than max_request_bytes (one line, "\n"-terminated).
std::string request_too_long_reply(std::size_t max_request_bytes);

// One request line (without its newline; surrounding blanks and a trailing CR are ignored).
struct ControlRequest {
  enum class Kind { kStatus, kTrace, kFaultReset, kJog, kInvalid };
  Kind kind = Kind::kInvalid;
  double trace_seconds = 0;  // kTrace: 0 < trace_seconds <= max_trace_seconds, finite
  JogCommand jog;            // kJog: within `jog_limits` (parse_jog_arguments)
  std::string command;       // the first word (for a handler's failure message)
  std::string error_reply;   // kInvalid: one line starting "error: ", "\n"-terminated
};
ControlRequest parse_control_request(std::string_view line, double max_trace_seconds,
                                     const JogLimits& jog_limits = {});

}  // namespace antisway::ctl
