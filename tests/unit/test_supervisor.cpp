// The supervisor's state machine, transition by transition. Statuswords are CiA 402's (Table of
// the power drive system states, masks 0x4F / 0x6F); the expected controlwords are the commands
// CiA 402 defines for each transition.
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "daemon/app/event_log.hpp"
#include "daemon/core/supervisor.hpp"

namespace antisway::core {
namespace {

namespace cw = drivers::cia402::controlword;

// Statuswords as a CiA 402 drive reports them.
constexpr std::uint16_t kSwitchOnDisabled = 0x0250;
constexpr std::uint16_t kReadyToSwitchOn = 0x0231;
constexpr std::uint16_t kSwitchedOn = 0x0233;
constexpr std::uint16_t kOperationEnabled = 0x0237;
constexpr std::uint16_t kQuickStopActive = 0x0217;
constexpr std::uint16_t kFault = 0x0218;

constexpr std::int64_t kMs = 1'000'000;

class RecordingSink final : public EventSink {
 public:
  bool push(const CoreEvent& e) noexcept override {
    events.push_back(e);
    return true;
  }
  std::vector<CoreEvent> events;
};

class SupervisorTest : public ::testing::Test {
 protected:
  SupervisorTest() : sup_(config(), &sink_) {}
  static SupervisorConfig config() {
    SupervisorConfig c;
    c.at_rest_hold_s = 0.010;  // 10 ticks
    c.enable.sequence_timeout_s = 0.1;
    c.enable.step_timeout_s = 0.05;
    c.stop_timeout_s = 1.0;
    c.disable_timeout_s = 0.05;
    c.quick_stop_timeout_s = 0.5;
    return c;
  }
  SupervisorCommand tick(std::uint16_t sw, bool button = false, double v = 0.0, double theta = 0.0,
                         bool plan_expired = false) {
    return tick_with_scheme_rule(std::nullopt, sw, button, v, theta, plan_expired);
  }
  // As tick(), with the running scheme's at-rest rule (ControllerScheme::at_rest) given.
  SupervisorCommand tick_with_scheme_rule(std::optional<bool> scheme_at_rest, std::uint16_t sw,
                                          bool button = false, double v = 0.0, double theta = 0.0,
                                          bool plan_expired = false) {
    now_ += kMs;
    SupervisorTick in;
    in.now_ns = now_;
    in.have_drive_status = true;
    in.statusword = sw;
    in.button_pressed = button;
    in.cart_velocity_mps = v;
    in.theta_rad = theta;
    in.plan_expired = plan_expired;
    in.scheme_at_rest = scheme_at_rest;
    return sup_.step(in);
  }
  // start-up -> commissioning -> (enable sequence) -> ready.
  void to_ready() {
    sup_.begin_commissioning(now_);
    sup_.commissioning_finished(now_, true, "ok");
    EXPECT_EQ(tick(kSwitchOnDisabled).controlword, cw::kShutdown);   // transition 2
    EXPECT_EQ(tick(kReadyToSwitchOn).controlword, cw::kSwitchOn);    // transition 3
    EXPECT_EQ(tick(kSwitchedOn).controlword, cw::kEnableOperation);  // transition 4
    const SupervisorCommand c = tick(kOperationEnabled);
    ASSERT_EQ(sup_.state(), SupervisorState::kReady);
    EXPECT_EQ(c.controlword, cw::kEnableOperation);
  }
  std::string last_reason() const { return sup_.last_reason(); }

  RecordingSink sink_;
  Supervisor sup_;
  std::int64_t now_ = 0;
};

TEST_F(SupervisorTest, StartsInStartUpWithoutProcessData) {
  const SupervisorCommand c = tick(0);
  EXPECT_EQ(c.state, SupervisorState::kStartUp);
  EXPECT_FALSE(c.cyclic);
  EXPECT_FALSE(c.run_scheme);
}

TEST_F(SupervisorTest, CommissioningSendsNothingUntilTheSdoPlansSucceeded) {
  sup_.begin_commissioning(now_);
  EXPECT_EQ(sup_.state(), SupervisorState::kCommissioning);
  EXPECT_FALSE(tick(kSwitchOnDisabled).cyclic);
  sup_.commissioning_finished(now_, true, "ok");
  const SupervisorCommand c = tick(kSwitchOnDisabled);
  EXPECT_TRUE(c.cyclic);
  EXPECT_FALSE(c.run_scheme);
  EXPECT_EQ(c.controlword, cw::kShutdown);
}

TEST_F(SupervisorTest, CommissioningFailureIsAFaultWithItsReason) {
  sup_.begin_commissioning(now_);
  sup_.commissioning_finished(now_, false, "SDO commissioning failed");
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  EXPECT_EQ(last_reason(), "SDO commissioning failed");
  ASSERT_EQ(sink_.events.size(), 2u);
  EXPECT_EQ(sink_.events[1].kind, EventKind::kFault);
  EXPECT_EQ(sink_.events[1].from, static_cast<std::uint8_t>(SupervisorState::kCommissioning));
}

TEST_F(SupervisorTest, EnableSequenceReachesReadyAndHoldsTheCart) {
  to_ready();
  EXPECT_EQ(last_reason(), "drive in Operation enabled");
  const SupervisorCommand c = tick(kOperationEnabled);
  EXPECT_TRUE(c.run_scheme);
  EXPECT_FALSE(c.operator_reference);  // reference 0: the cart is held
}

TEST_F(SupervisorTest, DriveThatNeverEnablesIsAFault) {
  sup_.begin_commissioning(now_);
  sup_.commissioning_finished(now_, true, "ok");
  for (int i = 0; i < 150 && sup_.state() == SupervisorState::kCommissioning; ++i) {
    tick(kSwitchOnDisabled);
  }
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  EXPECT_EQ(last_reason(),
            "drive did not reach 'Ready to switch on' within 0.05 s (last statusword 0x0250 "
            "'Switch on disabled')");
  // 50 ms after the first step (the first tick after commissioning).
  EXPECT_EQ(sup_.last_transition_ns(), 51 * kMs);
}

// No TPDO at all: the whole sequence's timeout, 0.1 s after the loop's first step.
TEST_F(SupervisorTest, DriveWithoutStatuswordFaultsAtTheEnableTimeout) {
  sup_.begin_commissioning(now_);
  sup_.commissioning_finished(now_, true, "ok");
  for (int i = 0; i < 150 && sup_.state() == SupervisorState::kCommissioning; ++i) {
    now_ += kMs;
    SupervisorTick in;
    in.now_ns = now_;
    EXPECT_EQ(sup_.step(in).controlword, cw::kDisableVoltage);
  }
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  EXPECT_EQ(last_reason(),
            "drive did not reach 'Operation enabled' within 0.1 s (no statusword received)");
  EXPECT_EQ(sup_.last_transition_ns(), 101 * kMs);
}

TEST_F(SupervisorTest, ButtonStartsOperatingAndRestReturnsToReady) {
  to_ready();
  SupervisorCommand c = tick(kOperationEnabled, true, 0.0);
  EXPECT_EQ(c.state, SupervisorState::kOperating);
  EXPECT_TRUE(c.operator_reference);
  EXPECT_EQ(last_reason(), "operator button pressed");
  // Released but still moving: stays operating.
  for (int i = 0; i < 50; ++i) tick(kOperationEnabled, false, 0.5);
  EXPECT_EQ(sup_.state(), SupervisorState::kOperating);
  // At rest, but the hold time (10 ms) must pass first.
  for (int i = 0; i < 5; ++i) tick(kOperationEnabled, false, 0.0);
  EXPECT_EQ(sup_.state(), SupervisorState::kOperating);
  for (int i = 0; i < 10; ++i) tick(kOperationEnabled, false, 0.0);
  EXPECT_EQ(sup_.state(), SupervisorState::kReady);
  EXPECT_EQ(last_reason(), "buttons released and crane at rest");
}

TEST_F(SupervisorTest, SwingingPayloadIsNotAtRestWhenItPassesThroughZero) {
  to_ready();
  tick(kOperationEnabled, true);
  // theta = 0 but theta_dot = 0.2 rad/s: amplitude 0.2/2.557 rad = 4.5 deg > 2 deg.
  for (int i = 0; i < 50; ++i) {
    now_ += kMs;
    SupervisorTick in;
    in.now_ns = now_;
    in.have_drive_status = true;
    in.statusword = kOperationEnabled;
    in.theta_dot_rad_s = 0.2;
    sup_.step(in);
  }
  EXPECT_EQ(sup_.state(), SupervisorState::kOperating);
}

TEST_F(SupervisorTest, ControlledStopRunsTheSchemeWithZeroReferenceThenDisables) {
  to_ready();
  tick(kOperationEnabled, true, 1.0);
  sup_.request_stop(now_, "stop requested (signal)");
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kControlled);
  SupervisorCommand c = tick(kOperationEnabled, true, 0.8, 0.05);
  EXPECT_TRUE(c.run_scheme);
  EXPECT_FALSE(c.operator_reference);  // the button no longer drives it
  EXPECT_EQ(c.controlword, cw::kEnableOperation);
  for (int i = 0; i < 12; ++i) c = tick(kOperationEnabled, false, 0.0, 0.0);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kDisabling);
  c = tick(kOperationEnabled);
  EXPECT_EQ(c.controlword, cw::kDisableVoltage);  // transition 9
  EXPECT_FALSE(c.run_scheme);
  c = tick(kSwitchOnDisabled);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopped);
  EXPECT_EQ(last_reason(), "drive disabled at rest");
  EXPECT_EQ(c.controlword, cw::kDisableVoltage);
}

// A scheme with its own at-rest rule (antisway) decides instead of the 2 deg amplitude limit:
// a load swinging by 1 deg (26 mm on 1.5 m) with the cart still is not at rest while the scheme
// says so, and the release ends on the scheme's hold at once (its rule has its own hold time).
TEST_F(SupervisorTest, TheSchemesAtRestRuleEndsTheOperatorsRelease) {
  to_ready();
  tick_with_scheme_rule(false, kOperationEnabled, true, 0.5);
  ASSERT_EQ(sup_.state(), SupervisorState::kOperating);
  const double one_deg = 0.01745;
  for (int i = 0; i < 50; ++i) tick_with_scheme_rule(false, kOperationEnabled, false, 0.0, one_deg);
  EXPECT_EQ(sup_.state(), SupervisorState::kOperating);  // the supervisor's own rule: at rest
  tick_with_scheme_rule(true, kOperationEnabled, false, 0.0, 0.0);
  EXPECT_EQ(sup_.state(), SupervisorState::kReady);
  EXPECT_EQ(last_reason(), "buttons released and crane at rest");
}

// The controlled stop disables the drive only on the scheme's rule; a scheme that holds while
// the cart still moves (it cannot: the cart limit stays) is not taken for at rest.
TEST_F(SupervisorTest, ControlledStopEndsOnTheSchemesAtRestRule) {
  to_ready();
  tick_with_scheme_rule(false, kOperationEnabled, true, 1.0);
  sup_.request_stop(now_, "stop requested (signal)");
  for (int i = 0; i < 50; ++i) tick_with_scheme_rule(false, kOperationEnabled, false, 0.0, 0.0);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kControlled);
  tick_with_scheme_rule(true, kOperationEnabled, false, 0.05, 0.0);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kControlled);
  tick_with_scheme_rule(true, kOperationEnabled, false, 0.0, 0.0);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kDisabling);
  EXPECT_EQ(last_reason(), "cart and sway at rest: disabling");
}

TEST_F(SupervisorTest, StopThatTakesTooLongFallsBackToTheDrivesQuickStop) {
  to_ready();
  sup_.request_stop(now_, "stop requested (signal)");
  SupervisorCommand c;
  for (int i = 0; i < 1002; ++i) c = tick(kOperationEnabled, false, 0.5);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kQuickStop);
  c = tick(kOperationEnabled, false, 0.5);
  EXPECT_EQ(c.controlword, cw::kQuickStop);  // transition 11
  EXPECT_FALSE(c.run_scheme);
  // Quick stop option 2: the drive ends in Switch on disabled by itself.
  tick(kQuickStopActive, false, 0.2);
  c = tick(kSwitchOnDisabled, false, 0.0);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopped);
  EXPECT_EQ(last_reason(), "quick stop ended: drive disabled");
}

TEST_F(SupervisorTest, NonFiniteForceRequestsAStopAndPersistingOneAQuickStop) {
  to_ready();
  tick(kOperationEnabled, true, 1.0);
  sup_.force_not_finite(now_);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  EXPECT_EQ(last_reason(), "non-finite force command");
  // One more bad tick now and then is tolerated...
  tick(kOperationEnabled, false, 1.0);
  tick(kOperationEnabled, false, 1.0);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kControlled);
  // ...eleven in a row are not (limit 10).
  for (int i = 0; i < 11; ++i) {
    tick(kOperationEnabled, false, 1.0);
    sup_.force_not_finite(now_);
  }
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kQuickStop);
}

TEST_F(SupervisorTest, ExpiredPlanStopsAndStillMissingWhileStoppingQuickStops) {
  to_ready();
  tick(kOperationEnabled, false, 0.0, 0.0, true);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  EXPECT_EQ(last_reason(), "no usable MPC plan");
  for (int i = 0; i < 501; ++i) tick(kOperationEnabled, false, 0.5, 0.0, true);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kQuickStop);
}

TEST_F(SupervisorTest, DriveFaultBitIsAFaultWithVoltageDisabled) {
  to_ready();
  const SupervisorCommand c = tick(kFault);
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  EXPECT_EQ(last_reason(), "drive reports a fault (statusword bit 3)");
  EXPECT_EQ(c.controlword, cw::kDisableVoltage);
  EXPECT_FALSE(c.run_scheme);
}

TEST_F(SupervisorTest, DriveLeavingOperationEnabledIsAFault) {
  to_ready();
  tick(kSwitchOnDisabled);
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  EXPECT_EQ(last_reason(),
            "drive left Operation enabled (last statusword 0x0250 'Switch on disabled')");
}

// A drive that answers late still shows Operation enabled a while after disable voltage: it is
// waited for (disable_timeout_s, 50 ms here) and the stop ends cleanly.
TEST_F(SupervisorTest, ASlowDriveThatDisablesWithinTheTimeoutEndsStopped) {
  to_ready();
  sup_.request_stop(now_, "stop requested (signal)");
  for (int i = 0; i < 12 && sup_.stop_phase() != StopPhase::kDisabling; ++i)
    tick(kOperationEnabled);
  ASSERT_EQ(sup_.stop_phase(), StopPhase::kDisabling);
  for (int i = 0; i < 48; ++i) {
    EXPECT_EQ(tick(kOperationEnabled).controlword, cw::kDisableVoltage);
  }
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  tick(kSwitchOnDisabled);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopped);
  EXPECT_EQ(last_reason(), "drive disabled at rest");
}

TEST_F(SupervisorTest, ADriveThatDoesNotDisableFaultsNamingItsStatusword) {
  to_ready();
  sup_.request_stop(now_, "stop requested (signal)");
  for (int i = 0; i < 12 && sup_.stop_phase() != StopPhase::kDisabling; ++i)
    tick(kOperationEnabled);
  ASSERT_EQ(sup_.stop_phase(), StopPhase::kDisabling);
  const std::int64_t disabling_ns = sup_.last_transition_ns();
  for (int i = 0; i < 100 && sup_.state() == SupervisorState::kStopping; ++i) {
    tick(kOperationEnabled);
  }
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  EXPECT_EQ(sup_.last_transition_ns() - disabling_ns, 50 * kMs);
  EXPECT_EQ(last_reason(),
            "drive did not reach 'Switch on disabled' within 0.05 s (last statusword 0x0237 "
            "'Operation enabled')");
}

TEST_F(SupervisorTest, AQuickStopThatDoesNotEndDisablesVoltageNamingTheStatusword) {
  to_ready();
  sup_.request_stop(now_, "stop requested (signal)");
  for (int i = 0; i < 1002 && sup_.stop_phase() != StopPhase::kQuickStop; ++i) {
    tick(kOperationEnabled, false, 0.5);
  }
  ASSERT_EQ(sup_.stop_phase(), StopPhase::kQuickStop);
  const std::int64_t quick_stop_ns = sup_.last_transition_ns();
  for (int i = 0; i < 1000 && sup_.stop_phase() == StopPhase::kQuickStop; ++i) {
    tick(kQuickStopActive, false, 0.5);  // still moving: not done
  }
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kDisabling);
  EXPECT_EQ(sup_.last_transition_ns() - quick_stop_ns, 500 * kMs);
  EXPECT_EQ(last_reason(),
            "drive did not end its quick stop within 0.5 s (last statusword 0x0217 'Quick stop "
            "active'): disabling voltage");
}

// A reason that names a statusword is written once and kept: the log thread and the status may
// read it at any later time. After 32 of them the fixed text stands in.
TEST_F(SupervisorTest, ComposedReasonsStayAsWrittenAndRunOutToTheFixedText) {
  sup_.begin_commissioning(now_);
  sup_.commissioning_finished(now_, true, "ok");
  std::vector<const char*> reasons;
  const char* refused = "";
  for (int failure = 0; failure < 33; ++failure) {
    while (sup_.state() == SupervisorState::kCommissioning) tick(kSwitchOnDisabled);
    reasons.push_back(sup_.last_reason());
    ASSERT_TRUE(sup_.operator_fault_reset(now_, refused)) << refused;
  }
  const std::string first =
      "drive did not reach 'Ready to switch on' within 0.05 s (last statusword 0x0250 'Switch on "
      "disabled')";
  for (int i = 0; i < 32; ++i) EXPECT_EQ(reasons[static_cast<std::size_t>(i)], first) << i;
  EXPECT_NE(reasons[0], reasons[31]);  // each its own text
  EXPECT_STREQ(reasons[32], "drive did not complete the enable sequence");
}

TEST_F(SupervisorTest, FaultWithTheDriveStillEnabledQuickStopsItThenDisablesVoltage) {
  to_ready();
  sup_.fault(now_, "too many loop overruns");
  // CiA 402 transition 11: the drive ramps the cart down on its quick-stop deceleration.
  EXPECT_EQ(tick(kOperationEnabled, false, 0.8).controlword, cw::kQuickStop);
  EXPECT_EQ(tick(kQuickStopActive, false, 0.4).controlword, cw::kQuickStop);
  // At rest in Quick stop active: transition 12 to Switch on disabled.
  EXPECT_EQ(tick(kQuickStopActive, false, 0.0).controlword, cw::kDisableVoltage);
  EXPECT_EQ(tick(kSwitchOnDisabled).controlword, cw::kDisableVoltage);
  // A drive that faulted itself gets no quick stop (it is already in its fault reaction).
  EXPECT_EQ(tick(kFault).controlword, cw::kDisableVoltage);
}

TEST_F(SupervisorTest, FaultQuickStopEndsAfterItsTimeout) {
  to_ready();
  sup_.fault(now_, "too many loop overruns");
  for (int i = 0; i < 5000; ++i)
    EXPECT_EQ(tick(kOperationEnabled, false, 0.5).controlword, cw::kQuickStop) << i;
  EXPECT_EQ(tick(kOperationEnabled, false, 0.5).controlword, cw::kDisableVoltage);  // 5 s default
}

TEST_F(SupervisorTest, OperatorFaultResetRunsTheEnableSequenceAgain) {
  const char* refused = "";
  EXPECT_FALSE(sup_.operator_fault_reset(now_, refused));
  EXPECT_STREQ(refused, "no fault to reset: the supervisor is neither in fault nor stopped");
  to_ready();
  EXPECT_FALSE(sup_.operator_fault_reset(now_, refused));
  tick(kFault);  // the drive faulted (e.g. after its EMCY)
  ASSERT_EQ(sup_.state(), SupervisorState::kFault);
  tick(kFault);
  tick(kFault);
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);  // latched: no reset without the operator
  ASSERT_TRUE(sup_.operator_fault_reset(now_, refused));
  EXPECT_EQ(sup_.state(), SupervisorState::kCommissioning);
  EXPECT_EQ(last_reason(), "operator fault reset: enabling the drive again");
  // CiA 402 fault reset: a rising edge of controlword bit 7, then the enable sequence.
  bool edge = false;
  std::uint16_t previous = tick(kFault).controlword;
  for (int i = 0; i < 30 && !edge; ++i) {
    const std::uint16_t c = tick(kFault).controlword;
    edge = (c & cw::kFaultReset) && !(previous & cw::kFaultReset);
    previous = c;
  }
  EXPECT_TRUE(edge);
  EXPECT_EQ(tick(kSwitchOnDisabled).controlword, cw::kShutdown);
  EXPECT_EQ(tick(kReadyToSwitchOn).controlword, cw::kSwitchOn);
  EXPECT_EQ(tick(kSwitchedOn).controlword, cw::kEnableOperation);
  tick(kOperationEnabled);
  EXPECT_EQ(sup_.state(), SupervisorState::kReady);
}

TEST_F(SupervisorTest, ExternalFaultFromAnyStateIsLatched) {
  to_ready();
  sup_.fault(now_, "drive heartbeat lost");
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  sup_.request_stop(now_, "stop requested (signal)");
  tick(kOperationEnabled, true);
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
  EXPECT_EQ(last_reason(), "drive heartbeat lost");
}

TEST_F(SupervisorTest, StopBeforeTheDriveIsEnabledEndsStoppedAtOnce) {
  sup_.begin_commissioning(now_);
  sup_.request_stop(now_, "stop requested (signal)");
  EXPECT_EQ(sup_.state(), SupervisorState::kStopped);
}

TEST_F(SupervisorTest, EveryTransitionIsAnEventWithItsReason) {
  to_ready();
  tick(kOperationEnabled, true);
  sup_.request_stop(now_, "stop requested (signal)");
  std::vector<std::string> seen;
  for (const CoreEvent& e : sink_.events) {
    if (e.kind == EventKind::kStateChange) seen.push_back(e.reason);
  }
  const std::vector<std::string> expected = {"commissioning the nodes by SDO",
                                             "drive in Operation enabled",
                                             "operator button pressed", "stop requested (signal)"};
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(sup_.transitions(), 4u);
}

// The log words each event by its own kind and states: the transitions of a run whose disable
// then fails stay info, only the fault is an error.
TEST_F(SupervisorTest, TransitionsBeforeAFailedStepStayInfoInTheLog) {
  to_ready();
  sup_.request_stop(now_, "stop requested (signal)");
  for (int i = 0; i < 200 && sup_.state() == SupervisorState::kStopping; ++i) {
    tick(kOperationEnabled);
  }
  ASSERT_EQ(sup_.state(), SupervisorState::kFault);
  std::vector<std::pair<app::EventSeverity, std::string>> lines;
  for (const CoreEvent& e : sink_.events) {
    const app::EventLine l = app::describe_event(e, 0);
    lines.emplace_back(l.severity, l.text);
  }
  ASSERT_EQ(lines.size(), 6u);
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    EXPECT_EQ(lines[i].first, app::EventSeverity::kInfo) << lines[i].second;
  }
  EXPECT_EQ(lines.back().first, app::EventSeverity::kError);
  EXPECT_NE(lines[1].second.find("commissioning -> ready: drive in Operation enabled"),
            std::string::npos)
      << lines[1].second;
  EXPECT_NE(lines.back().second.find("fault: drive did not reach 'Switch on disabled'"),
            std::string::npos)
      << lines.back().second;
}

TEST(SupervisorConfigTest, RejectsNonPositiveTimes) {
  SupervisorConfig c;
  c.at_rest_hold_s = 0.0;
  EXPECT_THROW(Supervisor{c}, std::invalid_argument);
  c = {};
  c.enable.fault_reset_timeout_s = 0.0;
  EXPECT_THROW(Supervisor{c}, std::invalid_argument);
}

// The jogging state: entered only from ready, the drive kept in Operation enabled (CiA 402
// "enable operation", 0x000F) with the scheme off, left to ready, or through the drive's quick
// stop (0x0002) when the jog found the feedback wrong; a stop or a drive fault while jogging is
// handled as while operating.
bool begin_jog(Supervisor& sup, std::int64_t now_ns) {
  const char* refused = nullptr;
  return sup.begin_jog(now_ns, refused);
}

TEST_F(SupervisorTest, OnlyFromReady) {
  const char* refused = nullptr;
  EXPECT_FALSE(sup_.begin_jog(now_, refused));  // start-up
  ASSERT_NE(refused, nullptr);
  EXPECT_STREQ(refused,
               "the supervisor is not ready (drive enabled, crane at rest, no button pressed)");
  to_ready();
  tick(kOperationEnabled, true);
  ASSERT_EQ(sup_.state(), SupervisorState::kOperating);
  EXPECT_FALSE(begin_jog(sup_, now_));
}

TEST_F(SupervisorTest, JoggingKeepsTheDriveEnabledWithTheSchemeOff) {
  to_ready();
  ASSERT_TRUE(begin_jog(sup_, now_));
  EXPECT_EQ(sup_.state(), SupervisorState::kJogging);
  EXPECT_STREQ(to_string(sup_.state()), "jogging");
  const SupervisorCommand c = tick(kOperationEnabled, false, 0.05);
  EXPECT_TRUE(c.jog);
  EXPECT_TRUE(c.cyclic);
  EXPECT_FALSE(c.run_scheme);
  EXPECT_FALSE(c.operator_reference);
  EXPECT_EQ(c.controlword, 0x000F);
  sup_.end_jog(now_, "done", false);
  EXPECT_EQ(sup_.state(), SupervisorState::kReady);
  EXPECT_TRUE(tick(kOperationEnabled).run_scheme);
}

TEST_F(SupervisorTest, WrongFeedbackEndsThroughTheDrivesQuickStop) {
  to_ready();
  ASSERT_TRUE(begin_jog(sup_, now_));
  sup_.end_jog(now_, "the drive's feedback counted the move backwards: drive quick stop", true);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kQuickStop);
  EXPECT_EQ(tick(kOperationEnabled, false, 0.04).controlword, 0x0002);
  EXPECT_FALSE(tick(kQuickStopActive, false, 0.0).run_scheme);
  tick(kSwitchOnDisabled);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopped);
}

TEST_F(SupervisorTest, StopRequestWhileJoggingIsTheAntiSwayStop) {
  to_ready();
  ASSERT_TRUE(begin_jog(sup_, now_));
  sup_.request_stop(now_, "stop requested (signal)");
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kControlled);
  EXPECT_TRUE(tick(kOperationEnabled).run_scheme);  // as from operating
}

TEST_F(SupervisorTest, DriveFaultWhileJoggingIsAFault) {
  to_ready();
  ASSERT_TRUE(begin_jog(sup_, now_));
  tick(kFault);
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
}

}  // namespace
}  // namespace antisway::core
