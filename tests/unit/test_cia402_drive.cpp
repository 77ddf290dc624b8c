// The CiA 402 drive's process data against hand-computed frames (the README's CANopen defaults, node 1).
// Scaling: 100000 counts/m, rated torque 2000 mNm, gear 10, wheel 0.1 m -> 0.2 N per per mille.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <new>

#include "common/rt/alloc_counter.hpp"
#include "drivers/devices/cia402_drive.hpp"

// Counts heap allocations in this test binary, to check the per-cycle functions make none.
#include "alloc_counter_hooks.cpp"

namespace antisway::drivers {
namespace {

Cia402DriveConfig config(cia402::Mode mode) {
  Cia402DriveConfig c;
  c.node = 1;
  c.mode = mode;
  c.scaling.counts_per_metre = 100000;
  c.scaling.gear_ratio = 10;
  c.scaling.wheel_radius_m = 0.1;
  c.scaling.rated_torque_mnm = 2000;
  return c;
}

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

void expect_bytes(const CanFrame& f, std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(f.len, bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) {
    EXPECT_EQ(f.data[i], b) << "byte " << i;
    ++i;
  }
}

TEST(Cia402Drive, DefaultCobIdsFromNode) {
  const Cia402Drive d(config(cia402::Mode::kCyclicSynchronousTorque));
  EXPECT_EQ(d.tpdo1_cob_id(), 0x181u);
  EXPECT_EQ(d.tpdo2_cob_id(), 0x281u);
  EXPECT_EQ(d.rpdo1_cob_id(), 0x201u);
}

TEST(Cia402Drive, DecodesTpdo1StatuswordAndVelocity) {
  Cia402Drive d(config(cia402::Mode::kCyclicSynchronousTorque));
  // statusword 0x0637 (Operation enabled), velocity actual -1000 counts/s.
  CanFrame f = frame(0x181, {0x37, 0x06, 0x18, 0xFC, 0xFF, 0xFF});
  f.timestamp_ns = 5000;
  EXPECT_EQ(d.on_frame(f, 9999), DriveFrameStatus::kTpdo1);
  const DriveFeedback& fb = d.feedback();
  EXPECT_TRUE(fb.have_status);
  EXPECT_EQ(fb.statusword, 0x0637);
  EXPECT_EQ(fb.state, cia402::State::kOperationEnabled);
  EXPECT_FALSE(fb.fault);
  EXPECT_DOUBLE_EQ(fb.velocity_mps, -0.01);
  EXPECT_EQ(fb.status_time_ns, 5000u);
  EXPECT_FALSE(fb.have_position);
}

TEST(Cia402Drive, DecodesFaultAndWarningBits) {
  Cia402Drive d(config(cia402::Mode::kCyclicSynchronousTorque));
  EXPECT_EQ(d.on_frame(frame(0x181, {0x88, 0x02, 0, 0, 0, 0}), 7), DriveFrameStatus::kTpdo1);
  EXPECT_EQ(d.feedback().state, cia402::State::kFault);
  EXPECT_TRUE(d.feedback().fault);
  EXPECT_TRUE(d.feedback().warning);
  EXPECT_EQ(d.feedback().status_time_ns, 7u);  // no frame stamp: the time given
}

TEST(Cia402Drive, DecodesTpdo2PositionAndTorque) {
  Cia402Drive d(config(cia402::Mode::kCyclicSynchronousTorque));
  // position actual 250000 = 0x0003D090, torque actual -250 per mille = 0xFF06.
  EXPECT_EQ(d.on_frame(frame(0x281, {0x90, 0xD0, 0x03, 0x00, 0x06, 0xFF}), 1),
            DriveFrameStatus::kTpdo2);
  EXPECT_DOUBLE_EQ(d.feedback().position_m, 2.5);
  EXPECT_NEAR(d.feedback().force_n, -50.0, 1e-12);
  EXPECT_TRUE(d.feedback().have_position);
}

TEST(Cia402Drive, WrongLengthIsMalformedAndOtherIdsAreIgnored) {
  Cia402Drive d(config(cia402::Mode::kCyclicSynchronousTorque));
  EXPECT_EQ(d.on_frame(frame(0x181, {0x37, 0x06, 0x18, 0xFC, 0xFF}), 1),
            DriveFrameStatus::kMalformed);
  EXPECT_EQ(d.on_frame(frame(0x281, {0, 0, 0, 0, 0, 0, 0}), 1), DriveFrameStatus::kMalformed);
  EXPECT_EQ(d.malformed_frames(), 2u);
  EXPECT_FALSE(d.feedback().have_status);
  EXPECT_EQ(d.on_frame(frame(0x182, {0, 0}), 1), DriveFrameStatus::kNotForThisDrive);
  CanFrame ext = frame(0x181, {0x37, 0x06, 0, 0, 0, 0});
  ext.extended = true;
  EXPECT_EQ(d.on_frame(ext, 1), DriveFrameStatus::kNotForThisDrive);
}

TEST(Cia402Drive, EncodesCstRpdo1) {
  const Cia402Drive d(config(cia402::Mode::kCyclicSynchronousTorque));
  CanFrame f;
  // 50 N -> 250 per mille = 0x00FA; controlword 0x000F.
  EXPECT_EQ(d.encode_rpdo1(0x000F, 50.0, 123.0, f), CommandStatus::kOk);
  expect_bytes(f, 0x201, {0x0F, 0x00, 0xFA, 0x00});
}

TEST(Cia402Drive, EncodesCsvRpdo1) {
  const Cia402Drive d(config(cia402::Mode::kCyclicSynchronousVelocity));
  CanFrame f;
  // 1.23456 m/s -> 123456 counts/s = 0x0001E240; -0.4 N -> -2 per mille = 0xFFFE.
  EXPECT_EQ(d.encode_rpdo1(0x010F, -0.4, 1.23456, f), CommandStatus::kOk);
  expect_bytes(f, 0x201, {0x0F, 0x01, 0x40, 0xE2, 0x01, 0x00, 0xFE, 0xFF});
}

TEST(Cia402Drive, SaturatesAndRefusesNan) {
  const Cia402Drive d(config(cia402::Mode::kCyclicSynchronousTorque));
  CanFrame f;
  EXPECT_EQ(d.encode_rpdo1(0x000F, 1e7, 0.0, f), CommandStatus::kSaturated);
  expect_bytes(f, 0x201, {0x0F, 0x00, 0xFF, 0x7F});
  const CanFrame before = f;
  EXPECT_EQ(d.encode_rpdo1(0x000F, std::nan(""), 0.0, f), CommandStatus::kNotANumber);
  EXPECT_EQ(f.data, before.data);
  const Cia402Drive v(config(cia402::Mode::kCyclicSynchronousVelocity));
  EXPECT_EQ(v.encode_rpdo1(0x000F, 0.0, std::nan(""), f), CommandStatus::kNotANumber);
  EXPECT_EQ(v.encode_rpdo1(0x000F, 0.0, -1e9, f), CommandStatus::kSaturated);
  expect_bytes(f, 0x201, {0x0F, 0x00, 0x00, 0x00, 0x00, 0x80, 0x00, 0x00});
}

TEST(Cia402Drive, MappingsAreTheDesignDefaults) {
  const auto m = cia402_rpdo1_mapping(cia402::Mode::kCyclicSynchronousVelocity);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m.entry(0).mapping_value(), 0x60400010u);
  EXPECT_EQ(m.entry(1).mapping_value(), 0x60FF0020u);
  EXPECT_EQ(m.entry(2).mapping_value(), 0x60B20010u);
  EXPECT_EQ(cia402_rpdo1_mapping(cia402::Mode::kCyclicSynchronousTorque).entry(1).mapping_value(),
            0x60710010u);
  EXPECT_EQ(cia402_tpdo2_mapping().entry(1).mapping_value(), 0x60770010u);
}

TEST(Cia402Drive, PerCycleFunctionsDoNotAllocate) {
  Cia402Drive d(config(cia402::Mode::kCyclicSynchronousVelocity));
  const CanFrame t1 = frame(0x181, {0x37, 0x06, 0x18, 0xFC, 0xFF, 0xFF});
  const CanFrame t2 = frame(0x281, {0x90, 0xD0, 0x03, 0x00, 0x06, 0xFF});
  CanFrame out;
  const antisway::rt::alloc_counter::Scope allocations;
  for (int i = 0; i < 100; ++i) {
    d.on_frame(t1, 1);
    d.on_frame(t2, 1);
    d.encode_rpdo1(0x0F, 1.0 * i, 0.01 * i, out);
  }
  EXPECT_EQ(allocations.allocations(), 0u);
  EXPECT_EQ(d.feedback().statusword, 0x0637);  // the loop did run
}

TEST(Cia402Drive, RejectsBadConfiguration) {
  Cia402DriveConfig c = config(cia402::Mode::kCyclicSynchronousTorque);
  c.node = 0;
  EXPECT_THROW(Cia402Drive{c}, std::invalid_argument);
  c = config(static_cast<cia402::Mode>(8));
  EXPECT_THROW(Cia402Drive{c}, std::invalid_argument);
  c = config(cia402::Mode::kCyclicSynchronousTorque);
  c.scaling.rated_torque_mnm = 0;
  EXPECT_THROW(Cia402Drive{c}, std::invalid_argument);
}

}  // namespace
}  // namespace antisway::drivers
