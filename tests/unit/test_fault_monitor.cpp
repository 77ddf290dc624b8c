// FaultMonitor rule by rule, each a table of inputs and the decision the README's fault table
// gives (reason texts as the README and the operator see them). Node roles: drive 1,
// inclinometer 2, I/O module 3, a fourth watched node 4. NMT states are CiA 301's heartbeat
// bytes (0x00 boot-up, 0x04 stopped, 0x05 operational, 0x7F pre-operational).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "daemon/core/fault_monitor.hpp"

namespace antisway::core {
namespace {

namespace co = drivers::canopen;
using Kind = co::HeartbeatEventKind;

constexpr co::NmtState kOperational = static_cast<co::NmtState>(0x05);
constexpr co::NmtState kPreOperational = static_cast<co::NmtState>(0x7F);
constexpr co::NmtState kStopped = static_cast<co::NmtState>(0x04);
constexpr co::NmtState kBootUp = static_cast<co::NmtState>(0x00);

FaultMonitor monitor(bool fallback,
                     InclinometerFaultReaction reaction = InclinometerFaultReaction::kZvOpenLoop) {
  FaultMonitor m({1, 2, 3, reaction});
  m.set_fallback_present(fallback);
  return m;
}

co::HeartbeatEvent event(Kind kind, co::NodeId node, std::optional<co::NmtState> state) {
  return {kind, node, state, 0, ""};
}

std::string text(const char* s) { return s ? s : "(none)"; }

TEST(FaultMonitor, HeartbeatEventsByNodeRole) {
  struct Row {
    co::HeartbeatEvent e;
    const char* fault;
    const char* stop;
    const char* inclinometer;
    const char* buttons;
  };
  const Row rows[] = {
      {event(Kind::kTimeout, 1, {}), "drive heartbeat lost", nullptr, nullptr, nullptr},
      {event(Kind::kBootUp, 1, kBootUp), "drive rebooted (boot-up message)", nullptr, nullptr,
       nullptr},
      {event(Kind::kTimeout, 2, {}), nullptr, nullptr, "inclinometer heartbeat lost", nullptr},
      {event(Kind::kBootUp, 2, kBootUp), nullptr, nullptr,
       "inclinometer rebooted (boot-up message)", nullptr},
      {event(Kind::kTimeout, 3, {}), nullptr, nullptr, nullptr, "I/O module heartbeat lost"},
      {event(Kind::kBootUp, 3, kBootUp), nullptr, nullptr, nullptr,
       "I/O module rebooted (boot-up message)"},
      {event(Kind::kTimeout, 4, {}), nullptr, "heartbeat of a watched node lost", nullptr, nullptr},
      {event(Kind::kBootUp, 4, kBootUp), nullptr, "a watched node rebooted", nullptr, nullptr},
      // Neither a loss nor a reboot: nothing.
      {event(Kind::kStateChanged, 1, kOperational), nullptr, nullptr, nullptr, nullptr},
      {event(Kind::kRecovered, 1, kOperational), nullptr, nullptr, nullptr, nullptr},
  };
  for (const Row& row : rows) {
    FaultMonitor m = monitor(true);
    const FaultDecision d = m.on_heartbeat(row.e, true);
    const std::string what = "node " + std::to_string(row.e.node) + " " + co::to_string(row.e.kind);
    EXPECT_EQ(text(d.fault), text(row.fault)) << what;
    EXPECT_EQ(text(d.controlled_stop), text(row.stop)) << what;
    EXPECT_EQ(text(d.inclinometer_failed), text(row.inclinometer)) << what;
    EXPECT_EQ(text(d.buttons_lost), text(row.buttons)) << what;
    EXPECT_FALSE(d.send_nmt_start) << what;
  }
}

TEST(FaultMonitor, NothingIsAFaultBeforeCommissioning) {
  FaultMonitor m = monitor(false);
  const FaultDecision d = m.on_heartbeat(event(Kind::kTimeout, 1, {}), false);
  EXPECT_EQ(d.fault, nullptr);
  EXPECT_EQ(d.controlled_stop, nullptr);
  co::Emcy emcy;
  emcy.node = 1;
  emcy.error_code = 0x2310;
  EXPECT_EQ(m.on_emcy(emcy, false).fault, nullptr);
  EXPECT_EQ(m.status().last_emcy_code, 0x2310);  // recorded all the same
}

// Leaving operational counts only after the node was seen operational; dropping to
// pre-operational (CiA 301 0x1029 on a communication error) gets an NMT start to that node.
TEST(FaultMonitor, LeavingOperationalAfterItWasSeen) {
  FaultMonitor m = monitor(true);
  FaultDecision d = m.on_heartbeat(event(Kind::kStateChanged, 1, kPreOperational), true);
  EXPECT_EQ(d.fault, nullptr) << "pre-operational before the NMT start is no fault";
  m.on_heartbeat(event(Kind::kStateChanged, 1, kOperational), true);
  d = m.on_heartbeat(event(Kind::kStateChanged, 1, kPreOperational), true);
  EXPECT_EQ(text(d.fault), "drive left NMT operational");
  EXPECT_TRUE(d.send_nmt_start);
  EXPECT_EQ(d.nmt_start_node, 1);

  m.on_heartbeat(event(Kind::kStateChanged, 4, kOperational), true);
  d = m.on_heartbeat(event(Kind::kStateChanged, 4, kStopped), true);
  EXPECT_EQ(text(d.controlled_stop), "a watched node left NMT operational");
  EXPECT_FALSE(d.send_nmt_start) << "only pre-operational is started again";
}

// A cut cable: the node's heartbeat is lost (the fault), its own consumer of the master's
// heartbeat expires meanwhile (CiA 301 0x1029: pre-operational, no PDOs), and its heartbeat
// comes back saying pre-operational. The master starts it (the fault stays for the operator).
TEST(FaultMonitor, HeartbeatBackInPreOperationalGetsAnNmtStart) {
  for (const co::NodeId node : {1, 2, 3, 4}) {
    FaultMonitor m = monitor(true);
    m.on_heartbeat(event(Kind::kStateChanged, node, kOperational), true);
    m.on_heartbeat(event(Kind::kTimeout, node, {}), true);
    const FaultDecision d = m.on_heartbeat(event(Kind::kRecovered, node, kPreOperational), true);
    EXPECT_TRUE(d.send_nmt_start) << "node " << int{node};
    EXPECT_EQ(d.nmt_start_node, node);
    EXPECT_EQ(d.fault, nullptr) << "its return is no new fault";
    EXPECT_EQ(d.controlled_stop, nullptr);
  }
  // Back operational (a silent transmitter, not a cut cable): nothing to start.
  FaultMonitor m = monitor(true);
  m.on_heartbeat(event(Kind::kStateChanged, 1, kOperational), true);
  m.on_heartbeat(event(Kind::kTimeout, 1, {}), true);
  EXPECT_FALSE(m.on_heartbeat(event(Kind::kRecovered, 1, kOperational), true).send_nmt_start);
  // Never seen operational since commissioning (still being started): not this rule's business.
  FaultMonitor fresh = monitor(true);
  fresh.on_heartbeat(event(Kind::kTimeout, 1, {}), true);
  EXPECT_FALSE(
      fresh.on_heartbeat(event(Kind::kRecovered, 1, kPreOperational), true).send_nmt_start);
  // Before commissioning nothing.
  FaultMonitor early = monitor(true);
  early.on_heartbeat(event(Kind::kStateChanged, 1, kOperational), true);
  EXPECT_FALSE(
      early.on_heartbeat(event(Kind::kRecovered, 1, kPreOperational), false).send_nmt_start);
}

TEST(FaultMonitor, InclinometerFailureReactionPerFallbackAndSetting) {
  struct Row {
    bool fallback;
    InclinometerFaultReaction reaction;
    bool stop;
  };
  const Row rows[] = {
      {false, InclinometerFaultReaction::kZvOpenLoop, true},  // no fallback: stop on the scheme
      {true, InclinometerFaultReaction::kZvOpenLoop, false},  // degraded, the operator drives
      {true, InclinometerFaultReaction::kControlledStop, true},
  };
  for (const Row& row : rows) {
    FaultMonitor m = monitor(row.fallback, row.reaction);
    const FaultDecision d =
        m.check_inclinometer(drivers::InclinometerStatus::kStale, false, true, true);
    EXPECT_EQ(text(d.inclinometer_failed), "inclinometer stale (no slope PDO in time)");
    EXPECT_EQ(text(d.controlled_stop),
              row.stop ? "inclinometer stale (no slope PDO in time)" : "(none)")
        << row.fallback << " " << to_string(row.reaction);
    EXPECT_TRUE(m.inclinometer_failed());
    // Latched: the next failure decides nothing.
    const FaultDecision again = m.on_heartbeat(event(Kind::kTimeout, 2, {}), true);
    EXPECT_EQ(again.inclinometer_failed, nullptr);
    EXPECT_EQ(again.controlled_stop, nullptr);
    EXPECT_EQ(text(m.inclinometer_reason()), "inclinometer stale (no slope PDO in time)");
  }
}

TEST(FaultMonitor, InclinometerChecks) {
  struct Row {
    drivers::InclinometerStatus status;
    bool frozen, started, commissioned;
    const char* failed;
  };
  using S = drivers::InclinometerStatus;
  const Row rows[] = {
      {S::kOk, false, true, true, nullptr},
      {S::kStale, false, true, true, "inclinometer stale (no slope PDO in time)"},
      {S::kOutOfRange, false, true, true, "inclinometer out of range"},
      {S::kOk, true, true, true,
       "inclinometer frozen (value unchanged while the cart accelerates)"},
      {S::kStale, false, false, true, nullptr},  // the estimate has not started: start-up
      {S::kStale, false, true, false, nullptr},  // not commissioned
  };
  for (const Row& row : rows) {
    FaultMonitor m = monitor(true);
    const FaultDecision d =
        m.check_inclinometer(row.status, row.frozen, row.started, row.commissioned);
    EXPECT_EQ(text(d.inclinometer_failed), text(row.failed))
        << drivers::to_string(row.status) << " frozen " << row.frozen;
  }
}

TEST(FaultMonitor, EmcyFromTheDriveFaultsFromASensorStops) {
  FaultMonitor m = monitor(true);
  co::Emcy emcy;
  emcy.node = 1;
  emcy.error_code = 0x2310;  // CiA 402: continuous over current
  FaultDecision d = m.on_emcy(emcy, true);
  EXPECT_EQ(text(d.fault), "EMCY from the drive");
  EXPECT_EQ(m.status().last_emcy_node, 1);
  EXPECT_EQ(m.status().last_emcy_code, 0x2310);
  emcy.node = 2;
  emcy.error_code = 0x5000;  // CiA 301: device hardware
  d = m.on_emcy(emcy, true);
  EXPECT_EQ(d.fault, nullptr);
  EXPECT_EQ(text(d.controlled_stop), "EMCY from a sensor node");
  // Error code 0x0000 is "error reset / no error": no reaction, the last EMCY stays.
  emcy.error_code = 0x0000;
  d = m.on_emcy(emcy, true);
  EXPECT_EQ(d.fault, nullptr);
  EXPECT_EQ(d.controlled_stop, nullptr);
  EXPECT_EQ(m.status().last_emcy_code, 0x5000);
}

// With a hoist (node 4) its losses and EMCYs name it and stop the travel before the fault (its
// own brake holds the load); a hoist button held from start-up counts only once every button was
// seen released, as a travel button.
TEST(FaultMonitor, TheHoistNodeStopsTheTravelThenFaults) {
  FaultMonitor m({1, 2, 3, InclinometerFaultReaction::kZvOpenLoop, 4});
  m.set_fallback_present(true);
  FaultDecision d = m.on_heartbeat(event(Kind::kTimeout, 4, {}), true);
  EXPECT_EQ(text(d.fault_after_stop), "hoist drive heartbeat lost");
  EXPECT_EQ(d.fault, nullptr);
  EXPECT_EQ(d.controlled_stop, nullptr);
  d = m.on_heartbeat(event(Kind::kBootUp, 4, kBootUp), true);
  EXPECT_EQ(text(d.fault_after_stop), "hoist drive rebooted (boot-up message)");
  co::Emcy emcy;
  emcy.node = 4;
  emcy.error_code = 0x2310;
  d = m.on_emcy(emcy, true);
  EXPECT_EQ(text(d.fault_after_stop), "EMCY from the hoist drive");
  EXPECT_EQ(d.controlled_stop, nullptr);
  // Without a hoist node 4 is any watched node, as before.
  EXPECT_EQ(text(monitor(true).on_heartbeat(event(Kind::kTimeout, 4, {}), true).controlled_stop),
            "heartbeat of a watched node lost");

  ButtonInputs held;
  held.health = drivers::InputHealth::kOk;
  held.sample.hoist_down = true;
  EXPECT_FALSE(m.on_buttons(held).buttons.hoist_down) << "held from start-up";
  ButtonInputs released;
  released.health = drivers::InputHealth::kOk;
  EXPECT_FALSE(m.on_buttons(released).buttons.hoist_down);
  EXPECT_TRUE(m.on_buttons(held).buttons.hoist_down) << "armed once released";
}

TEST(FaultMonitor, BusWatchActions) {
  struct Row {
    BusAction action;
    const char* fault;
    const char* stop;
    bool nmt_start_all;
    bool event;
  };
  const char* reason = "CAN bus: some reason";
  const Row rows[] = {
      {BusAction::kNone, nullptr, nullptr, false, false},
      {BusAction::kControlledStop, reason, nullptr, false, true},
      {BusAction::kFault, nullptr, nullptr, false, true},
      {BusAction::kAttemptRecovery, nullptr, nullptr, false, false},
      {BusAction::kRecovered, nullptr, nullptr, true, true},
  };
  for (const Row& row : rows) {
    FaultMonitor m = monitor(true);
    const FaultDecision d = m.on_bus(row.action, drivers::BusState::kErrorPassive, reason);
    const char* expected_stop = row.action == BusAction::kControlledStop ? reason : nullptr;
    const char* expected_fault = row.action == BusAction::kFault ? reason : nullptr;
    EXPECT_EQ(text(d.controlled_stop), text(expected_stop)) << to_string(row.action);
    EXPECT_EQ(text(d.fault), text(expected_fault)) << to_string(row.action);
    EXPECT_EQ(d.send_nmt_start, row.nmt_start_all) << to_string(row.action);
    if (row.nmt_start_all) {
      EXPECT_EQ(d.nmt_start_node, 0);
    }
    EXPECT_EQ(d.bus_event, row.event) << to_string(row.action);
    EXPECT_EQ(text(m.status().bus_reason), row.event ? reason : "");
    EXPECT_EQ(m.status().bus_state, drivers::BusState::kErrorPassive);
  }
}

ButtonInputs buttons(drivers::InputHealth health, bool forward, bool backward = false) {
  ButtonInputs in;
  in.health = health;
  in.both_pressed = forward && backward;
  in.sample.forward = forward && !backward;
  in.sample.backward = backward && !forward;
  return in;
}

TEST(FaultMonitor, ButtonsCountOnlyOnceSeenReleased) {
  using H = drivers::InputHealth;
  FaultMonitor m = monitor(true);
  // No data at start-up is not a loss; a button held from start-up does not count.
  EXPECT_EQ(m.on_buttons(buttons(H::kNoData, false)).lost, nullptr);
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, false)).buttons.forward);  // armed now
  EXPECT_TRUE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
  // Stale after they were armed: lost, once.
  ButtonsDecision d = m.on_buttons(buttons(H::kStale, true));
  EXPECT_EQ(text(d.lost), "button inputs stale (no PDO or sample in time)");
  EXPECT_FALSE(d.buttons.forward);
  EXPECT_TRUE(m.status().buttons_lost);
  EXPECT_EQ(m.on_buttons(buttons(H::kStale, true)).lost, nullptr);
  // Back, but the button still held: released until both were seen released.
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
  EXPECT_TRUE(m.status().buttons_lost);
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, false)).buttons.forward);
  EXPECT_FALSE(m.status().buttons_lost);
  EXPECT_TRUE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
}

TEST(FaultMonitor, BothButtonsReadReleasedAndDisarm) {
  using H = drivers::InputHealth;
  FaultMonitor m = monitor(true);
  m.on_buttons(buttons(H::kOk, false));
  ButtonsDecision d = m.on_buttons(buttons(H::kOk, true, true));
  EXPECT_TRUE(d.both_pressed);
  EXPECT_TRUE(d.both_pressed_began);
  EXPECT_FALSE(d.buttons.forward || d.buttons.backward);
  d = m.on_buttons(buttons(H::kOk, true, true));
  EXPECT_TRUE(d.both_pressed);
  EXPECT_FALSE(d.both_pressed_began);
  // One released, the other still held: not before both were released.
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
  m.on_buttons(buttons(H::kOk, false));
  EXPECT_TRUE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
}

TEST(FaultMonitor, IoModuleHeartbeatLossHoldsTheButtonsUntilItRecovers) {
  using H = drivers::InputHealth;
  FaultMonitor m = monitor(true);
  m.on_buttons(buttons(H::kOk, false));
  m.on_heartbeat(event(Kind::kTimeout, 3, {}), true);
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, false)).buttons.forward) << "not re-armed yet";
  m.on_heartbeat(event(Kind::kRecovered, 3, kOperational), true);
  m.on_buttons(buttons(H::kOk, false));
  EXPECT_TRUE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
}

TEST(FaultMonitor, FaultResetRefusals) {
  struct Row {
    const char* name;
    FaultResetInputs in;
    bool fallback;
    const char* refused;
  };
  FaultResetInputs ok;
  ok.drive_heartbeat_missing = false;
  ok.drive_have_status = true;
  ok.drive_status_age_ns = 10'000'000;
  ok.inclinometer_healthy = true;
  auto with = [&](auto change) {
    FaultResetInputs in = ok;
    change(in);
    return in;
  };
  const Row rows[] = {
      {"all well", ok, true, nullptr},
      {"heartbeat", with([](auto& i) { i.drive_heartbeat_missing = true; }), true,
       "the drive's heartbeat is still missing"},
      {"no status", with([](auto& i) { i.drive_have_status = false; }), true,
       "no fresh statusword from the drive (its PDOs are missing)"},
      // Fresh means under 50 ms old (a few cycles).
      {"status 49 ms", with([](auto& i) { i.drive_status_age_ns = 49'000'000; }), true, nullptr},
      {"status 50 ms", with([](auto& i) { i.drive_status_age_ns = 50'000'000; }), true,
       "no fresh statusword from the drive (its PDOs are missing)"},
      {"pre-operational", with([](auto& i) {
         i.drive_have_status = false;
         i.drive_pre_operational = true;
       }),
       true, "drive pre-operational: NMT start sent; reset again once its PDOs flow"},
      {"pre-operational, stale", with([](auto& i) {
         i.drive_status_age_ns = 2'000'000'000;
         i.drive_pre_operational = true;
       }),
       true, "drive pre-operational: NMT start sent; reset again once its PDOs flow"},
      // Its statusword still fresh: pre-operational alone decides nothing here.
      {"pre-operational, fresh", with([](auto& i) { i.drive_pre_operational = true; }), true,
       nullptr},
      {"inclinometer, fallback", with([](auto& i) { i.inclinometer_healthy = false; }), true,
       nullptr},
      {"inclinometer, no fallback", with([](auto& i) { i.inclinometer_healthy = false; }), false,
       "the inclinometer still fails"},
      // A pushed free cart faster than the speed limit: enabled, the drive would trip the guard
      // again (the soak saw a reset accepted at 2.7 m/s, the guard's fault 6 ms later), or take
      // it over beyond the margin (another at 1.279 m/s reached 1.304 m/s during the enable).
      {"cart beyond the speed limit", with([](auto& i) { i.cart_beyond_speed_limit = true; }), true,
       "the cart runs faster than the speed limit (pushed or coasting): reset once it has slowed "
       "(the drive needs safety.overspeed_margin_mps to take it over)"},
  };
  for (const Row& row : rows) {
    FaultMonitor m = monitor(row.fallback);
    EXPECT_EQ(text(m.fault_reset_refusal(row.in)), text(row.refused)) << row.name;
  }
  FaultMonitor stop = monitor(true, InclinometerFaultReaction::kControlledStop);
  EXPECT_EQ(text(stop.fault_reset_refusal(with([](auto& i) { i.inclinometer_healthy = false; }))),
            "the inclinometer still fails");
  FaultMonitor bus = monitor(true);
  bus.on_bus(BusAction::kNone, drivers::BusState::kBusOff, "");
  EXPECT_EQ(text(bus.fault_reset_refusal(ok)), "the CAN bus is still bus-off or down");
  bus.on_bus(BusAction::kNone, drivers::BusState::kDown, "");
  EXPECT_EQ(text(bus.fault_reset_refusal(ok)), "the CAN bus is still bus-off or down");
  FaultMonitor rebooted = monitor(true);
  rebooted.on_heartbeat(event(Kind::kBootUp, 1, kBootUp), true);
  EXPECT_EQ(text(rebooted.fault_reset_refusal(ok)),
            "the drive rebooted since commissioning (its PDO set-up is gone): restart antiswayd");
}

TEST(FaultMonitor, FaultResetAnswers) {
  FaultMonitor m = monitor(true);
  m.check_inclinometer(drivers::InclinometerStatus::kStale, false, true, true);
  // Refused (here by the supervisor): counted, its text kept, the latch stays.
  FaultResetAnswer a = m.answer_fault_reset("no fault to reset", true);
  EXPECT_FALSE(a.accepted);
  EXPECT_FALSE(a.decision.send_nmt_start);
  EXPECT_EQ(m.status().fault_resets_refused, 1u);
  EXPECT_EQ(text(m.status().last_fault_reset), "no fault to reset");
  EXPECT_TRUE(m.inclinometer_failed());
  // Accepted with the inclinometer still failing (the fallback drives): the latch stays.
  a = m.answer_fault_reset(nullptr, false);
  EXPECT_TRUE(a.accepted);
  EXPECT_FALSE(a.inclinometer_cleared);
  EXPECT_TRUE(m.inclinometer_failed());
  // Accepted with it healthy: cleared; NMT start to all nodes (0).
  a = m.answer_fault_reset(nullptr, true);
  EXPECT_TRUE(a.accepted);
  EXPECT_EQ(text(a.text), "accepted: enabling the drive again");
  EXPECT_TRUE(a.inclinometer_cleared);
  EXPECT_FALSE(m.inclinometer_failed());
  EXPECT_TRUE(a.decision.send_nmt_start);
  EXPECT_EQ(a.decision.nmt_start_node, 0);
  EXPECT_EQ(m.status().fault_resets_accepted, 2u);
}

// The refusal for a drive back pre-operational starts the drive (node 1), and only the drive.
TEST(FaultMonitor, FaultResetRefusedForAPreOperationalDriveStartsIt) {
  FaultMonitor m = monitor(true);
  FaultResetInputs in;
  in.drive_have_status = true;
  in.drive_status_age_ns = 1'000'000'000;
  in.drive_pre_operational = true;
  in.inclinometer_healthy = true;
  const char* refused = m.fault_reset_refusal(in);
  FaultResetAnswer a = m.answer_fault_reset(refused, true);
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(text(a.text), "drive pre-operational: NMT start sent; reset again once its PDOs flow");
  EXPECT_TRUE(a.decision.send_nmt_start);
  EXPECT_EQ(a.decision.nmt_start_node, 1);
  EXPECT_EQ(m.status().fault_resets_refused, 1u);
  // Any other refusal sends nothing.
  in.drive_pre_operational = false;
  a = m.answer_fault_reset(m.fault_reset_refusal(in), true);
  EXPECT_EQ(text(a.text), "no fresh statusword from the drive (its PDOs are missing)");
  EXPECT_FALSE(a.decision.send_nmt_start);
}

// In ready (drive enabled, crane at rest) a reset gives a degraded axis its sway feedback back
// when the inclinometer is healthy again; unhealthy, the answer names why; elsewhere (moving)
// it is refused and the latch stays.
TEST(FaultMonitor, InclinometerResetInReady) {
  using S = drivers::InclinometerStatus;
  struct Row {
    const char* name;
    bool ready;
    bool healthy;
    S status;
    bool frozen;
    bool heartbeat_missing;
    const char* text;
  };
  const Row rows[] = {
      {"healthy", true, true, S::kOk, false, false,
       "accepted: the inclinometer is healthy again: sway feedback back"},
      {"stale", true, false, S::kStale, false, false,
       "the inclinometer still fails: stale (no slope PDO in time)"},
      {"out of range", true, false, S::kOutOfRange, false, false,
       "the inclinometer still fails: out of range"},
      {"no data", true, false, S::kNoData, false, false,
       "the inclinometer still fails: no slope received"},
      {"frozen", true, false, S::kOk, true, false,
       "the inclinometer still fails: frozen (value unchanged while the cart accelerates)"},
      {"heartbeat", true, true, S::kOk, false, true,
       "the inclinometer still fails: heartbeat missing"},
      {"moving", false, true, S::kOk, false, false,
       "the crane is not at rest in ready: reset the inclinometer once the cart has stopped (no "
       "switch from the open-loop fallback to closed loop in motion)"},
  };
  for (const Row& row : rows) {
    FaultMonitor m = monitor(true);
    m.check_inclinometer(S::kStale, false, true, true);
    ASSERT_TRUE(m.inclinometer_failed());
    FaultResetInputs in;
    in.inclinometer_healthy = row.healthy;
    in.inclinometer_status = row.status;
    in.inclinometer_frozen = row.frozen;
    in.inclinometer_heartbeat_missing = row.heartbeat_missing;
    const FaultResetAnswer a = m.answer_inclinometer_reset(row.ready, in);
    const bool accept = row.ready && row.healthy && !row.heartbeat_missing;
    EXPECT_EQ(text(a.text), row.text) << row.name;
    EXPECT_EQ(a.accepted, accept) << row.name;
    EXPECT_EQ(a.inclinometer_cleared, accept) << row.name;
    EXPECT_EQ(m.inclinometer_failed(), !accept) << row.name;
    EXPECT_EQ(text(m.status().last_fault_reset), row.text) << row.name;
    EXPECT_EQ(m.status().fault_resets_accepted, accept ? 1u : 0u) << row.name;
    EXPECT_EQ(m.status().fault_resets_refused, accept ? 0u : 1u) << row.name;
    EXPECT_FALSE(a.decision.send_nmt_start) << row.name << ": the drive stays as it is";
    if (accept) {
      // Latch cleared: a new failure latches (and degrades) again.
      EXPECT_NE(m.check_inclinometer(S::kStale, false, true, true).inclinometer_failed, nullptr);
    }
  }
}

// A button held through the fault does not start the cart after the reset.
TEST(FaultMonitor, AcceptedFaultResetDisarmsTheButtons) {
  using H = drivers::InputHealth;
  FaultMonitor m = monitor(true);
  m.on_buttons(buttons(H::kOk, false));
  EXPECT_TRUE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
  m.answer_fault_reset(nullptr, true);
  EXPECT_FALSE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
  m.on_buttons(buttons(H::kOk, false));
  EXPECT_TRUE(m.on_buttons(buttons(H::kOk, true)).buttons.forward);
}

}  // namespace
}  // namespace antisway::core
