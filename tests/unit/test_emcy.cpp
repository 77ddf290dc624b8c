// EMCY decode against CiA 301 7.2.7.3.1 (0x80 + node; code LE, error register, 5 vendor bytes).
#include <gtest/gtest.h>

#include "drivers/canopen/emcy.hpp"

namespace antisway::drivers::canopen {
namespace {

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

TEST(Emcy, DecodesOverCurrentFromDrive) {
  // candump: 081 [8] 10 23 03 01 02 03 04 05 -> node 1, 0x2310, register 0x03.
  const auto r = decode_emcy(frame(0x081, {0x10, 0x23, 0x03, 0x01, 0x02, 0x03, 0x04, 0x05}));
  ASSERT_EQ(r.status, EmcyDecodeStatus::kOk);
  EXPECT_EQ(r.emcy.node, 1);
  EXPECT_EQ(r.emcy.error_code, 0x2310);
  EXPECT_EQ(r.emcy.error_register, 0x03);
  EXPECT_EQ(r.emcy.vendor, (std::array<std::uint8_t, 5>{1, 2, 3, 4, 5}));
  EXPECT_FALSE(r.emcy.is_error_reset());
  EXPECT_STREQ(emcy_error_code_text(0x2310), "continuous over current");
  EXPECT_EQ(describe(r.emcy),
            "node 1 EMCY 0x2310 (continuous over current), register 0x03 (generic, current), "
            "vendor 01 02 03 04 05");
}

TEST(Emcy, ErrorResetAndNode127) {
  const auto r = decode_emcy(frame(0x0FF, {0, 0, 0, 0, 0, 0, 0, 0}));
  ASSERT_EQ(r.status, EmcyDecodeStatus::kOk);
  EXPECT_EQ(r.emcy.node, 127);
  EXPECT_TRUE(r.emcy.is_error_reset());
}

TEST(Emcy, RejectsSyncOtherIdsAndWrongLength) {
  EXPECT_EQ(decode_emcy(frame(0x080, {})).status, EmcyDecodeStatus::kNotEmcy);
  EXPECT_EQ(decode_emcy(frame(0x181, {0, 0, 0, 0, 0, 0, 0, 0})).status, EmcyDecodeStatus::kNotEmcy);
  const auto r = decode_emcy(frame(0x081, {0x10, 0x23, 0x03}));
  EXPECT_EQ(r.status, EmcyDecodeStatus::kWrongLength);
  EXPECT_STRNE(r.reason, "");
}

TEST(Emcy, RoundTripThroughBuilder) {
  const CanFrame f = emcy_frame(3, 0x8130, 0x11, {9, 8, 7, 6, 5});
  EXPECT_EQ(f.id, 0x083u);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[0], 0x30);
  EXPECT_EQ(f.data[1], 0x81);
  EXPECT_EQ(f.data[2], 0x11);
  EXPECT_EQ(f.data[7], 5);
}

TEST(Emcy, ErrorCodeClasses) {
  EXPECT_STREQ(emcy_error_code_text(0x0000), "error reset or no error");
  EXPECT_STREQ(emcy_error_code_text(0x8130), "life guard error or heartbeat error");
  EXPECT_STREQ(emcy_error_code_text(0x8210), "PDO not processed due to length error");
  EXPECT_STREQ(emcy_error_code_text(0x3210), "DC link over-voltage");
  EXPECT_STREQ(emcy_error_code_text(0x8611), "following error");
  // Not in the exact table: sub-class from the high byte, class from the high nibble.
  EXPECT_STREQ(emcy_error_code_text(0x2399), "current, device output side");
  EXPECT_STREQ(emcy_error_code_text(0x4201), "device temperature");
  EXPECT_STREQ(emcy_error_code_text(0x5123), "device hardware");
  EXPECT_STREQ(emcy_error_code_text(0x9001), "external error");
  EXPECT_STREQ(emcy_error_code_text(0xFF42), "device specific");
  EXPECT_STREQ(emcy_error_code_text(0xA000), "unknown error code");
  EXPECT_EQ(error_register_text(0x00), "none");
  EXPECT_EQ(error_register_text(0x91), "generic, communication, manufacturer");
}

}  // namespace
}  // namespace antisway::drivers::canopen
