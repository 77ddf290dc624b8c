// How the log words the loop's events (daemon/app/event_log.cpp): a node reaching NMT
// operational on a normal start is information, leaving it a warning, both naming the state; a
// phase of the controlled stop is not a transition "stopping -> stopping". Texts written by hand.
#include <gtest/gtest.h>

#include "daemon/app/event_log.hpp"
#include "daemon/core/supervisor.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/canopen/nmt.hpp"

namespace antisway::app {
namespace {

namespace co = drivers::canopen;
using core::CoreEvent;
using core::EventKind;
using core::SupervisorState;

CoreEvent heartbeat(co::HeartbeatEventKind kind, double state, const char* reason) {
  CoreEvent e;
  e.time_ns = 1'500'000'000;
  e.kind = EventKind::kHeartbeat;
  e.node = 1;
  e.code = static_cast<std::uint32_t>(kind);
  e.value_a = state;
  e.reason = reason;
  return e;
}

// Node 1 reporting NMT state `to`, described with the run's origin 1 s before the event's 1.5 s.
EventLine state_change(co::NmtState to) {
  return describe_event(
      heartbeat(co::HeartbeatEventKind::kStateChanged, static_cast<double>(to), "state changed"),
      1'000'000'000);
}

TEST(EventLog, ANodeReachingOperationalIsInformationNamingTheState) {
  const EventLine l = state_change(co::NmtState::kOperational);
  EXPECT_EQ(l.severity, EventSeverity::kInfo);
  EXPECT_EQ(l.text, "t=0.500 s heartbeat of node 1: state changed (operational)");
}

TEST(EventLog, ANodeLeavingOperationalOrSilentIsAWarning) {
  const EventLine pre = state_change(co::NmtState::kPreOperational);
  EXPECT_EQ(pre.severity, EventSeverity::kWarning);
  EXPECT_EQ(pre.text, "t=0.500 s heartbeat of node 1: state changed (pre-operational)");
  const EventLine lost =
      describe_event(heartbeat(co::HeartbeatEventKind::kTimeout, -1.0, "heartbeat timeout"), 0);
  EXPECT_EQ(lost.severity, EventSeverity::kWarning);
  EXPECT_EQ(lost.text, "t=1.500 s heartbeat of node 1: heartbeat timeout");
}

TEST(EventLog, AStopPhaseIsNotATransitionToItself) {
  CoreEvent e;
  e.time_ns = 2'000'000'000;
  e.kind = EventKind::kStateChange;
  e.from = e.to = static_cast<std::uint8_t>(SupervisorState::kStopping);
  e.code = static_cast<std::uint32_t>(core::StopPhase::kDisabling);
  e.reason = "cart and sway at rest: disabling";
  EXPECT_EQ(describe_event(e, 0).text,
            "t=2.000 s supervisor: stopping, disabling: cart and sway at rest: disabling");
  e.from = static_cast<std::uint8_t>(SupervisorState::kReady);
  e.reason = "stop requested (--duration reached)";
  EXPECT_EQ(describe_event(e, 0).text,
            "t=2.000 s supervisor: ready -> stopping: stop requested (--duration reached)");
}

}  // namespace
}  // namespace antisway::app
