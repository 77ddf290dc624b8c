// The hoist axis against a hand-written CiA 402 hoist drive: the statusword each controlword
// leads to (CiA 402's state machine, written out here), position and velocity actual in
// increments of a drum with 100 000 increments per metre (1.5 m of rope at increment 0), and the
// frames' bytes as CiA 301 lays them out. The fault rows: drive fault, feedback lost, the rope
// length out of range or jumping, the fault reset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "daemon/core/hoist_axis.hpp"

namespace antisway::core {
namespace {

using control::HoistCommand;
using control::HoistLimit;

constexpr double kPerMetre = 100000.0;
constexpr std::int64_t kPeriodNs = 1'000'000;

HoistAxisConfig config() {
  HoistAxisConfig c;
  c.drive.drum.increments_per_metre = kPerMetre;
  c.drive.drum.drum_diameter_m = 0.2;
  c.drive.drum.rated_torque_mnm = 2000.0;
  c.drive.drum.rope_length_at_reference_m = 1.5;
  c.reference.rope_length_min_m = 0.5;
  c.reference.rope_length_max_m = 10.0;
  c.reference.speed_max_mps = 0.5;
  c.reference.acceleration_max_mps2 = 0.5;
  c.reference.period_s = 1e-3;
  return c;
}

std::uint16_t u16(const drivers::CanFrame& f, int at) {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
std::int32_t i32(const drivers::CanFrame& f, int at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | f.data[at + i];
  return static_cast<std::int32_t>(v);
}

// A CiA 402 drive in CSV whose speed follows the target at once.
struct FakeHoist {
  std::uint16_t statusword = 0x0240;  // Switch on disabled
  double position_inc = 0.0;          // 1.5 m of rope
  double velocity_inc_s = 0.0;
  bool silent = false;
  bool fault = false;
  double jump_inc = 0.0;  // added once to the next position sent

  void obey(const drivers::CanFrame& rpdo1) {
    const std::uint16_t cw = u16(rpdo1, 0);
    const std::int32_t target = i32(rpdo1, 2);
    if (fault) {
      statusword = 0x0218;  // Fault
      velocity_inc_s = 0.0;
      return;
    }
    const bool enabled = statusword == 0x0237;
    if ((cw & 0x0087) == 0x0006) statusword = 0x0221;  // shutdown: Ready to switch on
    if ((cw & 0x008F) == 0x0007) statusword = 0x0233;  // switch on: Switched on
    if ((cw & 0x008F) == 0x000F) statusword = 0x0237;  // enable operation
    if ((cw & 0x0086) == 0x0002 && (enabled || statusword == 0x0217)) statusword = 0x0217;
    if ((cw & 0x0082) == 0x0000) statusword = 0x0240;      // disable voltage
    velocity_inc_s = statusword == 0x0237 ? target : 0.0;  // quick stop: at once, here
    position_inc += velocity_inc_s * 1e-3;
  }
  void send(HoistAxis& axis, std::uint64_t now_ns) {
    if (silent) return;
    drivers::CanFrame t1{};
    t1.id = 0x184;
    t1.len = 6;
    const auto v = static_cast<std::int32_t>(std::lround(velocity_inc_s));
    const std::uint16_t sw = fault ? 0x0218 : statusword;
    t1.data[0] = sw & 0xFF;
    t1.data[1] = sw >> 8;
    std::memcpy(&t1.data[2], &v, 4);  // little-endian host, as CiA 301 lays it out
    axis.on_frame(t1, now_ns);
    drivers::CanFrame t2{};
    t2.id = 0x284;
    t2.len = 6;
    const auto p = static_cast<std::int32_t>(std::lround(position_inc + jump_inc));
    position_inc += jump_inc;
    jump_inc = 0.0;
    std::memcpy(&t2.data[0], &p, 4);
    const std::int16_t torque = -500;
    std::memcpy(&t2.data[4], &torque, 2);
    axis.on_frame(t2, now_ns);
  }
  double rope_m() const { return 1.5 + position_inc / kPerMetre; }
};

struct Rig {
  HoistAxis axis{config()};
  FakeHoist drive;
  std::int64_t now_ns = 1'000'000'000;
  HoistOutput out;

  HoistOutput tick(HoistCommand command = HoistCommand::kNone, bool hold = false) {
    drive.send(axis, static_cast<std::uint64_t>(now_ns));
    out = axis.tick({now_ns, command, hold, 1});
    axis.sync_sent();
    if (out.cyclic) drive.obey(out.rpdo1);
    now_ns += kPeriodNs;
    return out;
  }
  void run(int n, HoistCommand command = HoistCommand::kNone, bool hold = false) {
    for (int i = 0; i < n; ++i) tick(command, hold);
  }
  const char* run_until_fault(int n, HoistCommand command = HoistCommand::kNone) {
    for (int i = 0; i < n; ++i) {
      if (const char* r = tick(command).fault_reason) return r;
    }
    return nullptr;
  }
  void enable() {
    axis.start();
    run(20);
    ASSERT_EQ(axis.state(), HoistState::kEnabled);
  }
};

TEST(HoistAxis, NothingIsSentBeforeCommissioningIsDone) {
  Rig r;
  r.run(10);
  EXPECT_FALSE(r.out.cyclic);
  EXPECT_EQ(r.axis.state(), HoistState::kOff);
}

TEST(HoistAxis, EnablesThenTheButtonsDriveTheRopeOnTheRamp) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.enable());
  EXPECT_NEAR(r.axis.rope().length_m, 1.5, 1e-9);
  EXPECT_TRUE(r.axis.rope().valid);
  // Down for 1 s: 0.5 m/s^2 reaches 0.5 m/s, i.e. 50 000 increments/s in 0x60FF.
  r.run(1000, HoistCommand::kDown);
  EXPECT_EQ(u16(r.out.rpdo1, 0), 0x000F);
  EXPECT_EQ(r.out.rpdo1.id, 0x204u);
  EXPECT_EQ(i32(r.out.rpdo1, 2), 50000);
  // The rope paid out 0.25 m (the ramp's area), as the drive's position says.
  EXPECT_NEAR(r.drive.rope_m(), 1.75, 0.002);
  EXPECT_NEAR(r.axis.rope().length_m, r.drive.rope_m(), 0.001);
  EXPECT_GT(r.axis.rope().speed_mps, 0.49);
  // Held (the travel stops): ramps to 0 in 1 s, the buttons ignored.
  r.run(1000, HoistCommand::kDown, /*hold=*/true);
  EXPECT_EQ(i32(r.out.rpdo1, 2), 0);
  EXPECT_EQ(r.axis.state(), HoistState::kEnabled);
}

TEST(HoistAxis, TheSoftLimitStopsTheHookAndIsReportedOnce) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.enable());
  int changes = 0;
  for (int i = 0; i < 6000; ++i) {
    if (r.tick(HoistCommand::kUp).limit_changed) ++changes;
  }
  EXPECT_EQ(r.out.limit, HoistLimit::kUpper);
  EXPECT_EQ(changes, 1);
  EXPECT_GE(r.drive.rope_m(), 0.5 - 1e-6);
  EXPECT_LE(r.drive.rope_m(), 0.5 + 0.005);
  EXPECT_EQ(i32(r.out.rpdo1, 2), 0);
  EXPECT_EQ(r.axis.state(), HoistState::kEnabled);
}

TEST(HoistAxis, ADriveFaultIsAHoistFaultAndVoltageGoesOff) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.enable());
  r.run(300, HoistCommand::kDown);
  r.drive.fault = true;
  const char* reason = r.run_until_fault(5, HoistCommand::kDown);
  ASSERT_NE(reason, nullptr);
  EXPECT_STREQ(reason, "hoist drive fault (statusword bit 3)");
  EXPECT_EQ(r.axis.state(), HoistState::kFault);
  EXPECT_EQ(u16(r.out.rpdo1, 0), 0x0000);
  EXPECT_EQ(i32(r.out.rpdo1, 2), 0);
}

TEST(HoistAxis, LostFeedbackIsAFaultAfterTheStaleTimeAndAsManySyncs) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.enable());
  r.run(300, HoistCommand::kDown);
  r.drive.silent = true;
  int ticks = 0;
  const char* reason = nullptr;
  while (!reason && ticks < 100) {
    reason = r.tick(HoistCommand::kDown).fault_reason;
    ++ticks;
  }
  ASSERT_NE(reason, nullptr);
  EXPECT_NE(std::string(reason).find("hoist feedback lost"), std::string::npos) << reason;
  // The last frames came a tick before the silence: stale after 20 ms and 20 SYNCs.
  EXPECT_GE(ticks, 20);
  EXPECT_LE(ticks, 22);
  // Blind, the hoist is not driven on: voltage off, the brake holds.
  EXPECT_EQ(r.axis.state(), HoistState::kFault);
  EXPECT_EQ(u16(r.out.rpdo1, 0), 0x0000);
}

TEST(HoistAxis, ARopeOutOfRangeQuickStopsThenDisables) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.enable());
  r.run(200, HoistCommand::kDown);
  r.drive.jump_inc = 11.0 * kPerMetre;  // 12.6 m: beyond 10 m + 0.2 m
  const char* reason = r.run_until_fault(3, HoistCommand::kDown);
  ASSERT_NE(reason, nullptr);
  EXPECT_NE(std::string(reason).find("outside the soft limits"), std::string::npos) << reason;
  EXPECT_EQ(u16(r.out.rpdo1, 0), 0x0002) << "the drive is heard and enabled: its quick stop";
  EXPECT_FALSE(r.axis.rope().valid);
  EXPECT_NEAR(r.axis.rope().length_m, 1.5 + 0.01, 0.005) << "the last plausible length is kept";
  r.run(5);
  EXPECT_EQ(r.axis.state(), HoistState::kFault);
  EXPECT_EQ(u16(r.out.rpdo1, 0), 0x0000);
}

TEST(HoistAxis, ARopeThatJumpsIsImplausible) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.enable());
  r.run(100);
  r.drive.jump_inc = 0.05 * kPerMetre;  // 5 cm in a period: 100 times the speed limit
  const char* reason = r.run_until_fault(3);
  ASSERT_NE(reason, nullptr);
  EXPECT_NE(std::string(reason).find("jumped"), std::string::npos) << reason;
}

TEST(HoistAxis, TheFaultResetIsRefusedWhileTheCauseLastsAndEnablesAgain) {
  Rig r;
  ASSERT_NO_FATAL_FAILURE(r.enable());
  r.drive.jump_inc = 11.0 * kPerMetre;
  ASSERT_NE(r.run_until_fault(3), nullptr);
  r.run(10);
  ASSERT_EQ(r.axis.state(), HoistState::kFault);
  const char* refused = nullptr;
  EXPECT_FALSE(r.axis.fault_reset(r.now_ns, refused));
  EXPECT_NE(std::string(refused).find("still implausible"), std::string::npos) << refused;
  r.drive.jump_inc = -11.0 * kPerMetre;  // the encoder is right again
  r.run(2);
  ASSERT_TRUE(r.axis.fault_reset(r.now_ns, refused)) << refused;
  r.run(20);
  EXPECT_EQ(r.axis.state(), HoistState::kEnabled);
  EXPECT_TRUE(r.axis.rope().valid);
  EXPECT_NEAR(r.axis.rope().length_m, 1.5, 1e-6);
  r.drive.silent = true;
  r.run(40);
  EXPECT_FALSE(r.axis.fault_reset(r.now_ns, refused));
  EXPECT_NE(std::string(refused).find("does not answer"), std::string::npos) << refused;
}

}  // namespace
}  // namespace antisway::core
