// The supervisor's jogging state: entered only from ready, the drive kept in Operation enabled
// (CiA 402 command "enable operation", 0x000F) with the scheme off, left to ready, or through the
// drive's quick stop (0x0002) when the jog found the feedback wrong; a stop or a drive fault
// while jogging is handled as while operating.
#include <gtest/gtest.h>

#include <cstdint>

#include "daemon/core/supervisor.hpp"

namespace antisway::core {
namespace {

constexpr std::uint16_t kSwitchOnDisabled = 0x0250;
constexpr std::uint16_t kReadyToSwitchOn = 0x0231;
constexpr std::uint16_t kSwitchedOn = 0x0233;
constexpr std::uint16_t kOperationEnabled = 0x0237;
constexpr std::uint16_t kQuickStopActive = 0x0217;
constexpr std::uint16_t kFault = 0x0218;
constexpr std::int64_t kMs = 1'000'000;

class SupervisorJog : public ::testing::Test {
 protected:
  SupervisorCommand tick(std::uint16_t sw, bool button = false, double v = 0.0) {
    now_ += kMs;
    SupervisorTick in;
    in.now_ns = now_;
    in.have_drive_status = true;
    in.statusword = sw;
    in.button_pressed = button;
    in.cart_velocity_mps = v;
    return sup_.step(in);
  }
  void to_ready() {
    sup_.begin_commissioning(now_);
    sup_.commissioning_finished(now_, true, "ok");
    for (const std::uint16_t sw : {kSwitchOnDisabled, kReadyToSwitchOn, kSwitchedOn}) tick(sw);
    tick(kOperationEnabled);
    ASSERT_EQ(sup_.state(), SupervisorState::kReady);
  }
  bool begin() {
    const char* refused = nullptr;
    return sup_.begin_jog(now_, refused);
  }

  Supervisor sup_;
  std::int64_t now_ = 0;
};

TEST_F(SupervisorJog, OnlyFromReady) {
  const char* refused = nullptr;
  EXPECT_FALSE(sup_.begin_jog(now_, refused));  // start-up
  ASSERT_NE(refused, nullptr);
  EXPECT_STREQ(refused,
               "the supervisor is not ready (drive enabled, crane at rest, no button pressed)");
  to_ready();
  tick(kOperationEnabled, true);
  ASSERT_EQ(sup_.state(), SupervisorState::kOperating);
  EXPECT_FALSE(begin());
}

TEST_F(SupervisorJog, JoggingKeepsTheDriveEnabledWithTheSchemeOff) {
  to_ready();
  ASSERT_TRUE(begin());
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

TEST_F(SupervisorJog, WrongFeedbackEndsThroughTheDrivesQuickStop) {
  to_ready();
  ASSERT_TRUE(begin());
  sup_.end_jog(now_, "the drive's feedback counted the move backwards: drive quick stop", true);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kQuickStop);
  EXPECT_EQ(tick(kOperationEnabled, false, 0.04).controlword, 0x0002);
  EXPECT_FALSE(tick(kQuickStopActive, false, 0.0).run_scheme);
  tick(kSwitchOnDisabled);
  EXPECT_EQ(sup_.state(), SupervisorState::kStopped);
}

TEST_F(SupervisorJog, StopRequestWhileJoggingIsTheAntiSwayStop) {
  to_ready();
  ASSERT_TRUE(begin());
  sup_.request_stop(now_, "stop requested (signal)");
  EXPECT_EQ(sup_.state(), SupervisorState::kStopping);
  EXPECT_EQ(sup_.stop_phase(), StopPhase::kControlled);
  EXPECT_TRUE(tick(kOperationEnabled).run_scheme);  // as from operating
}

TEST_F(SupervisorJog, DriveFaultWhileJoggingIsAFault) {
  to_ready();
  ASSERT_TRUE(begin());
  tick(kFault);
  EXPECT_EQ(sup_.state(), SupervisorState::kFault);
}

}  // namespace
}  // namespace antisway::core
