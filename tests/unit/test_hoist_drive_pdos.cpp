// The hoist drive's PDOs, frame by frame: bytes written by hand from CiA 301 (little-endian
// values in the mapped order) and CiA 402 (0x6041, 0x606C, 0x6064, 0x6077 in; 0x6040, 0x60FF
// out), through the drum of test_hoist_drum (4096 increments per motor revolution, gear 20, drum
// 0.2 m, 2 falls, rated torque 2000 mNm, 1.5 m of rope at increment 1000): 260 759.46 increments
// per metre of hook travel.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "drivers/devices/hoist_drive.hpp"

namespace antisway::drivers {
namespace {

HoistDriveConfig hoist() {
  HoistDriveConfig c;
  c.drum.increments_per_motor_revolution = 4096.0;
  c.drum.gear_ratio = 20.0;
  c.drum.drum_diameter_m = 0.2;
  c.drum.reeving = 2;
  c.drum.rated_torque_mnm = 2000.0;
  c.drum.rope_length_at_reference_m = 1.5;
  c.drum.reference_position_increments = 1000;
  return c;
}

constexpr double kPerMetre = 81920.0 / (std::numbers::pi * 0.2 / 2.0);

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f{};
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (const std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

TEST(HoistDrivePdos, Tpdo1IsTheStateAndTheRopeSpeed) {
  HoistDrive d(hoist());
  // Statusword 0x0637 (Operation enabled, voltage, quick stop off, target reached bit 10),
  // velocity actual 26 076 = 0x000065DC increments/s: paying out 0.1 m/s.
  const CanFrame f = frame(0x184, {0x37, 0x06, 0xDC, 0x65, 0x00, 0x00});
  EXPECT_EQ(d.on_frame(f, 5'000), DriveFrameStatus::kTpdo1);
  const HoistFeedback& fb = d.feedback();
  EXPECT_TRUE(fb.have_status);
  EXPECT_EQ(fb.statusword, 0x0637);
  EXPECT_EQ(fb.state, cia402::State::kOperationEnabled);
  EXPECT_FALSE(fb.fault);
  EXPECT_NEAR(fb.rope_speed_mps, 26076.0 / kPerMetre, 1e-12);
  EXPECT_EQ(fb.status_time_ns, 5'000u);
  EXPECT_FALSE(fb.have_position);
}

TEST(HoistDrivePdos, Tpdo2IsTheRopeLengthAndTheHookForce) {
  HoistDrive d(hoist());
  // Position actual 1000 + 260 759 = 261 759 = 0x0003FE7F: one metre paid out from the
  // reference; torque actual -1000 per mille = 0xFC18: 800 N held on the hook.
  CanFrame f = frame(0x284, {0x7F, 0xFE, 0x03, 0x00, 0x18, 0xFC});
  f.timestamp_ns = 7'000;  // the kernel's stamp wins over the drain time
  EXPECT_EQ(d.on_frame(f, 9'000), DriveFrameStatus::kTpdo2);
  const HoistFeedback& fb = d.feedback();
  EXPECT_TRUE(fb.have_position);
  EXPECT_NEAR(fb.rope_length_m, 1.5 + 260759.0 / kPerMetre, 1e-12);
  EXPECT_NEAR(fb.hook_force_n, 800.0, 1e-9);
  EXPECT_EQ(fb.position_time_ns, 7'000u);
}

TEST(HoistDrivePdos, Rpdo1IsTheControlwordAndTheTargetVelocity) {
  const HoistDrive d(hoist());
  CanFrame out{};
  // Enable operation (0x000F), hoisting at 0.1 m/s: -26 076 = 0xFFFF9A24.
  ASSERT_EQ(d.encode_rpdo1(0x000F, -0.1, out), CommandStatus::kOk);
  EXPECT_EQ(out.id, 0x204u);
  ASSERT_EQ(out.len, 6);
  const std::uint8_t expected[6] = {0x0F, 0x00, 0x24, 0x9A, 0xFF, 0xFF};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(out.data[i], expected[i]) << "byte " << i;
}

TEST(HoistDrivePdos, NaNBuildsNoFrameAndAHugeSpeedIsClipped) {
  const HoistDrive d(hoist());
  CanFrame out = frame(0x123, {0xAA});
  EXPECT_EQ(d.encode_rpdo1(0x000F, std::numeric_limits<double>::quiet_NaN(), out),
            CommandStatus::kNotANumber);
  EXPECT_EQ(out.id, 0x123u) << "the frame is left as it was";
  ASSERT_EQ(d.encode_rpdo1(0x000F, 1e6, out), CommandStatus::kSaturated);
  EXPECT_EQ(out.data[2], 0xFF);  // INT32_MAX = 0x7FFFFFFF
  EXPECT_EQ(out.data[5], 0x7F);
}

TEST(HoistDrivePdos, WrongLengthRtrAndOtherIdsAreNotTakenForFeedback) {
  HoistDrive d(hoist());
  EXPECT_EQ(d.on_frame(frame(0x184, {0x37, 0x06, 0xDC}), 1), DriveFrameStatus::kMalformed);
  CanFrame rtr = frame(0x284, {});
  rtr.rtr = true;
  EXPECT_EQ(d.on_frame(rtr, 1), DriveFrameStatus::kMalformed);
  EXPECT_EQ(d.malformed_frames(), 2u);
  EXPECT_EQ(d.on_frame(frame(0x181, {0x37, 0x06, 0, 0, 0, 0}), 1),
            DriveFrameStatus::kNotForThisDrive);  // the travel drive's TPDO1
  CanFrame extended = frame(0x184, {0x37, 0x06, 0, 0, 0, 0});
  extended.extended = true;
  EXPECT_EQ(d.on_frame(extended, 1), DriveFrameStatus::kNotForThisDrive);
  EXPECT_FALSE(d.feedback().have_status);
  EXPECT_FALSE(d.feedback().have_position);
}

TEST(HoistDrivePdos, BadNodeOrCobIdIsRefusedByName) {
  HoistDriveConfig c = hoist();
  c.node = 0;
  EXPECT_THROW(HoistDrive{c}, std::invalid_argument);
  c = hoist();
  c.rpdo1_cob_id = 0x800;
  EXPECT_THROW(HoistDrive{c}, std::invalid_argument);
  c = hoist();
  c.drum.drum_diameter_m = 0.0;
  EXPECT_THROW(HoistDrive{c}, std::invalid_argument);
}

}  // namespace
}  // namespace antisway::drivers
