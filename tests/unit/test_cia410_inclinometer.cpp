// CiA 410 slope (0x6010, INTEGER16 in units of the resolution 0x6000, itself in 0.001 deg).
#include <gtest/gtest.h>

#include <numbers>

#include "drivers/devices/cia410_inclinometer.hpp"

namespace antisway::drivers {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

CanFrame slope(std::uint8_t lo, std::uint8_t hi, std::uint64_t stamp = 0) {
  CanFrame f;
  f.id = 0x182;
  f.len = 2;
  f.data[0] = lo;
  f.data[1] = hi;
  f.timestamp_ns = stamp;
  return f;
}

TEST(Cia410Inclinometer, SlopeWithResolution) {
  Cia410InclinometerConfig c;
  c.resolution_millideg = 10;  // 0.01 deg per count
  Cia410Inclinometer inc(c);
  EXPECT_EQ(inc.tpdo1_cob_id(), 0x182u);
  // 0x04B0 = 1200 counts = 12.00 deg.
  EXPECT_EQ(inc.on_frame(slope(0xB0, 0x04), 1000), InclinometerFrameStatus::kSlope);
  const InclinometerReading r = inc.read(1000);
  EXPECT_EQ(r.status, InclinometerStatus::kOk);
  EXPECT_EQ(r.raw, 1200);
  EXPECT_NEAR(r.angle_rad, 12.0 * kDeg, 1e-12);
  // 0xFF38 = -200 counts = -2 deg.
  inc.on_frame(slope(0x38, 0xFF), 2000);
  EXPECT_NEAR(inc.read(2000).angle_rad, -2.0 * kDeg, 1e-12);
}

TEST(Cia410Inclinometer, ResolutionReadAtCommissioning) {
  Cia410Inclinometer inc(Cia410InclinometerConfig{});  // default 0.001 deg
  inc.on_frame(slope(0xE8, 0x03), 1);                  // 1000 counts
  EXPECT_NEAR(inc.read(1).angle_rad, 1.0 * kDeg, 1e-12);
  inc.set_resolution(100);  // 0.1 deg
  EXPECT_NEAR(inc.read(1).angle_rad, 100.0 * kDeg, 1e-12);
  EXPECT_THROW(inc.set_resolution(0), std::invalid_argument);
}

TEST(Cia410Inclinometer, SignThenMountingOffset) {
  Cia410InclinometerConfig c;
  c.resolution_millideg = 10;
  c.invert_sign = true;
  c.mounting_offset_rad = 0.5 * kDeg;
  Cia410Inclinometer inc(c);
  inc.on_frame(slope(0x64, 0x00), 1);  // 100 counts = 1 deg -> -1 - 0.5 = -1.5 deg
  EXPECT_NEAR(inc.read(1).angle_rad, -1.5 * kDeg, 1e-12);
  EXPECT_NEAR(inc.angle_rad(-100), 0.5 * kDeg, 1e-12);
}

TEST(Cia410Inclinometer, StaleAfterTimeoutFromFrameStamp) {
  Cia410InclinometerConfig c;
  c.stale_after_ns = 20'000'000;
  Cia410Inclinometer inc(c);
  EXPECT_EQ(inc.read(0).status, InclinometerStatus::kNoData);
  inc.on_frame(slope(0x10, 0x00, 1'000'000), 5'000'000);  // the frame's stamp counts
  EXPECT_EQ(inc.read(21'000'000).status, InclinometerStatus::kOk);
  const InclinometerReading r = inc.read(21'000'001);
  EXPECT_EQ(r.status, InclinometerStatus::kStale);
  EXPECT_NEAR(r.angle_rad, 0.016 * kDeg, 1e-12);  // last value still reported
  inc.on_frame(slope(0x10, 0x00), 30'000'000);
  EXPECT_EQ(inc.read(30'000'000).status, InclinometerStatus::kOk);
  EXPECT_EQ(inc.read(29'000'000).status, InclinometerStatus::kOk);  // stamp after now: fresh
}

// With the SYNC period given, a master's stall (no SYNC sent) does not age the slope; the
// SYNCs that go out unanswered afterwards do.
TEST(Cia410Inclinometer, StaleOnlyAfterUnansweredSyncsWhenTheSyncPeriodIsGiven) {
  Cia410InclinometerConfig c;
  c.stale_after_ns = 20'000'000;
  c.sync_period_ns = 1'000'000;
  Cia410Inclinometer inc(c);
  inc.sync_sent();
  inc.on_frame(slope(0x10, 0x00, 1'000'000), 1'000'000);
  EXPECT_EQ(inc.read(40'000'000).status, InclinometerStatus::kOk);  // 39 ms stall, no SYNC
  for (int k = 0; k < 20; ++k) inc.sync_sent();
  EXPECT_EQ(inc.read(60'000'000).status, InclinometerStatus::kOk);
  inc.sync_sent();
  EXPECT_EQ(inc.read(61'000'000).status, InclinometerStatus::kStale);
}

TEST(Cia410Inclinometer, RangeCheck) {
  Cia410InclinometerConfig c;
  c.resolution_millideg = 10;
  c.max_abs_angle_rad = 10.0 * kDeg;
  Cia410Inclinometer inc(c);
  inc.on_frame(slope(0xE7, 0x03), 1);  // 9.99 deg
  EXPECT_EQ(inc.read(1).status, InclinometerStatus::kOk);
  inc.on_frame(slope(0xE9, 0x03), 2);  // 10.01 deg
  EXPECT_EQ(inc.read(2).status, InclinometerStatus::kOutOfRange);
  inc.on_frame(slope(0x17, 0xFC), 3);  // -1001 counts
  EXPECT_EQ(inc.read(3).status, InclinometerStatus::kOutOfRange);
}

TEST(Cia410Inclinometer, MalformedAndForeignFrames) {
  Cia410Inclinometer inc(Cia410InclinometerConfig{});
  CanFrame f = slope(1, 2);
  f.len = 3;
  EXPECT_EQ(inc.on_frame(f, 1), InclinometerFrameStatus::kMalformed);
  f.len = 1;
  EXPECT_EQ(inc.on_frame(f, 1), InclinometerFrameStatus::kMalformed);
  EXPECT_EQ(inc.malformed_frames(), 2u);
  EXPECT_EQ(inc.read(1).status, InclinometerStatus::kNoData);
  f = slope(1, 2);
  f.id = 0x183;
  EXPECT_EQ(inc.on_frame(f, 1), InclinometerFrameStatus::kNotForThisDevice);
}

TEST(Cia410Inclinometer, RejectsBadConfiguration) {
  Cia410InclinometerConfig c;
  c.stale_after_ns = 0;
  EXPECT_THROW(Cia410Inclinometer{c}, std::invalid_argument);
  c = {};
  c.resolution_millideg = 0;
  EXPECT_THROW(Cia410Inclinometer{c}, std::invalid_argument);
  c = {};
  c.max_abs_angle_rad = -1;
  EXPECT_THROW(Cia410Inclinometer{c}, std::invalid_argument);
}

}  // namespace
}  // namespace antisway::drivers
