// Fuzz target: the control socket's request reader (daemon/ctl/control_request.hpp), which
// ControlServer runs on every client's bytes. Input: 1 byte max_request_bytes - 16 (the server
// takes >= 16), 1 byte the read size the bytes arrive in (1 + b % 64, as recv() may split them
// anywhere), then the bytes the client sent.
//
// What must hold, checked against the bytes themselves rather than the reader's own output:
//  - the framing decision is the one the whole input gives, however the bytes were split into
//    reads; a line is the bytes before the first newline, and only when that newline is within
//    max_request_bytes; "too long" only after more than max_request_bytes without one;
//  - status and fault-reset are recognised exactly when the line, blanks and a trailing CR
//    trimmed, is that word; trace's duration is finite, within (0, 600] and what strtod reads
//    from the argument;
//  - every other line gets one reply line: "error: ...", ending in its only newline, no control
//    bytes (a terminal's escape sequences are never echoed), bounded in length.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "daemon/ctl/control_request.hpp"
#include "tests/fuzz/fuzz_input.hpp"

namespace {

using antisway::ctl::ControlRequest;
using antisway::ctl::RequestFraming;

constexpr double kMaxTraceSeconds = 600.0;

bool blank(char c) { return c == ' ' || c == '\t'; }

// The line with leading blanks and trailing blanks/CRs removed, written out by hand.
std::string trimmed(std::string_view line) {
  std::size_t begin = 0, end = line.size();
  while (begin < end && blank(line[begin])) ++begin;
  while (end > begin && (blank(line[end - 1]) || line[end - 1] == '\r')) --end;
  return std::string(line.substr(begin, end - begin));
}

void check_reply_line(const std::string& reply) {
  FUZZ_CHECK(reply.rfind("error: ", 0) == 0);
  FUZZ_CHECK(!reply.empty() && reply.back() == '\n');
  FUZZ_CHECK(reply.find('\n') == reply.size() - 1);
  for (const char c : reply.substr(0, reply.size() - 1)) {
    FUZZ_CHECK(static_cast<unsigned char>(c) >= 0x20 && c != 0x7F);
  }
  FUZZ_CHECK(reply.size() <= 200);  // two quoted 43-byte excerpts at most, and the command list
}

void check_request(std::string_view line) {
  const ControlRequest r = antisway::ctl::parse_control_request(line, kMaxTraceSeconds);
  const std::string t = trimmed(line);
  FUZZ_CHECK((r.kind == ControlRequest::Kind::kStatus) == (t == "status"));
  FUZZ_CHECK((r.kind == ControlRequest::Kind::kFaultReset) == (t == "fault-reset"));
  if (r.kind == ControlRequest::Kind::kTrace) {
    FUZZ_CHECK(t.rfind("trace", 0) == 0 && t.size() > 6 && blank(t[5]));
    FUZZ_CHECK(std::isfinite(r.trace_seconds));
    FUZZ_CHECK(r.trace_seconds > 0 && r.trace_seconds <= kMaxTraceSeconds);
    std::size_t arg = 5;
    while (arg < t.size() && blank(t[arg])) ++arg;
    const std::string argument = t.substr(arg);
    FUZZ_CHECK(argument.find('\0') == std::string::npos);
    char* end = nullptr;
    const double strtod_value = std::strtod(argument.c_str(), &end);
    FUZZ_CHECK(end == argument.c_str() + argument.size());
    FUZZ_CHECK(strtod_value == r.trace_seconds);
  }
  if (r.kind == ControlRequest::Kind::kInvalid) {
    check_reply_line(r.error_reply);
  } else {
    FUZZ_CHECK(r.error_reply.empty());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t max_request_bytes = 16 + data[0];
  const std::size_t read_size = 1 + data[1] % 64;
  const std::string_view sent(reinterpret_cast<const char*>(data + 2), size - 2);

  // The decision on all the bytes at once, from the bytes themselves.
  const std::size_t newline = sent.find('\n');
  const bool line_expected = newline != std::string_view::npos && newline <= max_request_bytes;
  const bool too_long_expected = !line_expected && sent.size() > max_request_bytes;

  // The server's way: append what one read returns, judge, read on while incomplete.
  std::string received;
  RequestFraming framing;
  for (std::size_t at = 0; at < sent.size(); at += read_size) {
    received.append(sent.substr(at, read_size));
    framing = antisway::ctl::frame_request(received, max_request_bytes);
    if (framing.kind != RequestFraming::Kind::kIncomplete) break;
  }
  FUZZ_CHECK((framing.kind == RequestFraming::Kind::kLine) == line_expected);
  FUZZ_CHECK((framing.kind == RequestFraming::Kind::kTooLong) == too_long_expected);
  if (framing.kind == RequestFraming::Kind::kLine) {
    FUZZ_CHECK(framing.line_bytes == newline);
    check_request(std::string_view(received).substr(0, framing.line_bytes));
  } else if (framing.kind == RequestFraming::Kind::kTooLong) {
    check_reply_line(antisway::ctl::request_too_long_reply(max_request_bytes));
  } else {
    // A client that closes its side without a newline: the server takes what it sent.
    FUZZ_CHECK(received.size() <= max_request_bytes);
    if (!received.empty()) check_request(received);
  }
  return 0;
}
