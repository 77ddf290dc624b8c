// The control socket's request reader without a socket (daemon/ctl/control_request.hpp): where a
// line ends, what it asks, the error lines an operator sees. The end-to-end behaviour over a real
// socket is test_control_server's.

#include <gtest/gtest.h>

#include <string>

#include "daemon/ctl/control_request.hpp"

namespace antisway::ctl {
namespace {

using Kind = ControlRequest::Kind;
using Framing = RequestFraming::Kind;

TEST(ControlRequestFraming, LineEndsAtTheFirstNewlineWithinTheLimit) {
  EXPECT_EQ(frame_request("stat", 16).kind, Framing::kIncomplete);
  const RequestFraming f = frame_request("status\ntrace 1\n", 16);
  EXPECT_EQ(f.kind, Framing::kLine);
  EXPECT_EQ(f.line_bytes, 6u);
  // 16 bytes then the newline (at index 16): still a line; 17 bytes without one: too long.
  EXPECT_EQ(frame_request(std::string(16, 'x') + "\n", 16).kind, Framing::kLine);
  EXPECT_EQ(frame_request(std::string(17, 'x'), 16).kind, Framing::kTooLong);
  EXPECT_EQ(frame_request(std::string(17, 'x') + "\n", 16).kind, Framing::kTooLong);
  EXPECT_EQ(frame_request(std::string(16, 'x'), 16).kind, Framing::kIncomplete);
}

TEST(ControlRequestParse, Commands) {
  EXPECT_EQ(parse_control_request("status", 600).kind, Kind::kStatus);
  EXPECT_EQ(parse_control_request(" \tstatus \r", 600).kind, Kind::kStatus);
  EXPECT_EQ(parse_control_request("fault-reset\r", 600).kind, Kind::kFaultReset);
  const ControlRequest t = parse_control_request("trace \t 2.5", 600);
  EXPECT_EQ(t.kind, Kind::kTrace);
  EXPECT_EQ(t.trace_seconds, 2.5);
  EXPECT_EQ(parse_control_request("trace 600", 600).trace_seconds, 600.0);
}

TEST(ControlRequestParse, ErrorLines) {
  const std::string commands =
      "commands: status, trace SECONDS, fault-reset, jog AXIS SPEED DISTANCE\n";
  EXPECT_EQ(parse_control_request("", 600).error_reply, "error: empty request; " + commands);
  EXPECT_EQ(parse_control_request("status now", 600).error_reply,
            "error: status takes no argument; " + commands);
  EXPECT_EQ(parse_control_request("fault-reset all", 600).error_reply,
            "error: fault-reset takes no argument; " + commands);
  EXPECT_EQ(parse_control_request("trace 600.5", 600).error_reply,
            "error: trace needs a duration in seconds, 0 < SECONDS <= 600, got '600.5'\n");
  EXPECT_EQ(parse_control_request("trace", 600).error_reply,
            "error: trace needs a duration in seconds, 0 < SECONDS <= 600, got ''\n");
  for (const char* bad :
       {"trace 0", "trace -1", "trace nan", "trace inf", "trace 1s", "trace +1"}) {
    const ControlRequest r = parse_control_request(bad, 600);
    EXPECT_EQ(r.kind, Kind::kInvalid) << bad;
    EXPECT_EQ(r.error_reply.rfind("error: trace needs a duration", 0), 0u) << bad;
  }
  // Control bytes are never echoed (an escape sequence would reach the operator's terminal).
  EXPECT_EQ(parse_control_request("\x1b[2Jreboot", 600).error_reply,
            "error: unknown command '?[2Jreboot'; " + commands);
  // At most 40 bytes of the command are quoted.
  EXPECT_EQ(parse_control_request(std::string(50, 'a'), 600).error_reply,
            "error: unknown command '" + std::string(40, 'a') + "...'; " + commands);
  EXPECT_EQ(request_too_long_reply(256), "error: request longer than 256 bytes; " + commands);
}

TEST(ControlRequest, JogIsParsedWithTheLimitsGiven) {
  const ControlRequest ok = parse_control_request("jog trolley -0.05 0.1", 600, {0.25, 1.0});
  ASSERT_EQ(ok.kind, ControlRequest::Kind::kJog);
  EXPECT_EQ(ok.jog.axis, "trolley");
  EXPECT_DOUBLE_EQ(ok.jog.speed_mps, -0.05);
  EXPECT_DOUBLE_EQ(ok.jog.distance_m, 0.1);
  const ControlRequest bad = parse_control_request("jog trolley 0.05 2", 600, {0.25, 1.0});
  EXPECT_EQ(bad.kind, ControlRequest::Kind::kInvalid);
  EXPECT_EQ(bad.error_reply, "error: the jog's distance must be above 0 and at most 1 m\n");
}

}  // namespace
}  // namespace antisway::ctl
