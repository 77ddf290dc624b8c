// PDO payloads against CiA 301 7.4.8 (entries packed LSB first, little-endian) and the mappings
// of the README's "CANopen on the bus", bytes computed by hand.
#include <gtest/gtest.h>

#include "drivers/canopen/pdo.hpp"

namespace antisway::drivers::canopen {
namespace {

TEST(Pdo, MappingValues) {
  EXPECT_EQ(PdoEntry::u16(0x6041, 0).mapping_value(), 0x60410010u);
  EXPECT_EQ(PdoEntry::i32(0x606C, 0).mapping_value(), 0x606C0020u);
  const PdoEntry e = PdoEntry::from_mapping_value(0x60B20010u, true);
  EXPECT_EQ(e.index, 0x60B2);
  EXPECT_EQ(e.subindex, 0);
  EXPECT_EQ(e.bit_length, 16);
}

TEST(Pdo, DriveTpdo1StatuswordAndVelocity) {
  // TPDO1 0x181: statusword 0x6041 (u16) = 0x0637, velocity actual 0x606C (i32) = -1000.
  const PdoMapping m{PdoEntry::u16(0x6041, 0), PdoEntry::i32(0x606C, 0)};
  EXPECT_EQ(m.byte_length(), 6);
  CanFrame f;
  f.id = 0x181;
  f.len = 6;
  const std::uint8_t bytes[] = {0x37, 0x06, 0x18, 0xFC, 0xFF, 0xFF};
  std::copy(std::begin(bytes), std::end(bytes), f.data.begin());
  std::int64_t v[2] = {};
  ASSERT_EQ(decode_pdo(m, f, v), PdoStatus::kOk);
  EXPECT_EQ(v[0], 0x0637);
  EXPECT_EQ(v[1], -1000);
}

TEST(Pdo, DriveRpdo1ControlwordTargetVelocityTorqueOffset) {
  // RPDO1 (CSV): controlword 0x000F, target velocity 0x60FF (i32) = 123456, torque offset 0x60B2
  // (i16) = -2 -> 0F 00 40 E2 01 00 FE FF.
  const PdoMapping m{PdoEntry::u16(0x6040, 0), PdoEntry::i32(0x60FF, 0), PdoEntry::i16(0x60B2, 0)};
  const std::int64_t v[] = {0x000F, 123456, -2};
  CanFrame f;
  ASSERT_EQ(encode_pdo(m, v, f), PdoStatus::kOk);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data, (std::array<std::uint8_t, 8>{0x0F, 0x00, 0x40, 0xE2, 0x01, 0x00, 0xFE, 0xFF}));
  std::int64_t back[3] = {};
  ASSERT_EQ(decode_pdo(m, f, back), PdoStatus::kOk);
  EXPECT_EQ(back[0], 0x000F);
  EXPECT_EQ(back[1], 123456);
  EXPECT_EQ(back[2], -2);
}

TEST(Pdo, EightBitTypesAndExtremes) {
  const PdoMapping m{PdoEntry::u8(0x6000, 1), PdoEntry::i8(0x2000, 1), PdoEntry::u32(0x2001, 0),
                     PdoEntry::i16(0x2002, 0)};
  const std::int64_t v[] = {255, -128, 0xFFFFFFFFll, -32768};
  CanFrame f;
  ASSERT_EQ(encode_pdo(m, v, f), PdoStatus::kOk);
  EXPECT_EQ(f.data, (std::array<std::uint8_t, 8>{0xFF, 0x80, 0xFF, 0xFF, 0xFF, 0xFF, 0x00, 0x80}));
  std::int64_t back[4] = {};
  ASSERT_EQ(decode_pdo(m, f, back), PdoStatus::kOk);
  EXPECT_EQ(back[0], 255);
  EXPECT_EQ(back[1], -128);
  EXPECT_EQ(back[2], 0xFFFFFFFFll);
  EXPECT_EQ(back[3], -32768);
}

TEST(Pdo, BitFieldsPackLsbFirst) {
  // Two 1-bit inputs then a 6-bit field: bits 0,1 then 2..7 of byte 0.
  const PdoMapping m{{0x6000, 1, 1, false}, {0x6000, 2, 1, false}, {0x6000, 3, 6, false}};
  const std::int64_t v[] = {1, 0, 0x2A};
  CanFrame f;
  ASSERT_EQ(encode_pdo(m, v, f), PdoStatus::kOk);
  EXPECT_EQ(f.len, 1);
  EXPECT_EQ(f.data[0], 0xA9);  // 0b101010_0_1
}

TEST(Pdo, WrongLengthIsAnErrorNotACrash) {
  const PdoMapping m{PdoEntry::u16(0x6041, 0), PdoEntry::i32(0x606C, 0)};
  std::int64_t v[2] = {7, 7};
  CanFrame f;
  f.len = 5;
  EXPECT_EQ(decode_pdo(m, f, v), PdoStatus::kFrameTooShort);
  f.len = 8;
  EXPECT_EQ(decode_pdo(m, f, v), PdoStatus::kFrameTooLong);
  f.len = 0;
  EXPECT_EQ(decode_pdo(m, f, v), PdoStatus::kFrameTooShort);
  EXPECT_EQ(v[0], 7);  // untouched on error
  f.len = 6;
  f.rtr = true;
  EXPECT_EQ(decode_pdo(m, f, v), PdoStatus::kRemoteFrame);
  std::int64_t one[1];
  f.rtr = false;
  EXPECT_EQ(decode_pdo(m, f, one), PdoStatus::kWrongValueCount);
}

TEST(Pdo, OutOfRangeValuesRejected) {
  const PdoMapping m{PdoEntry::u16(0x6040, 0), PdoEntry::i16(0x6071, 0)};
  CanFrame f;
  f.len = 3;
  const std::int64_t too_big[] = {65536, 0};
  EXPECT_EQ(encode_pdo(m, too_big, f), PdoStatus::kValueOutOfRange);
  const std::int64_t negative_unsigned[] = {-1, 0};
  EXPECT_EQ(encode_pdo(m, negative_unsigned, f), PdoStatus::kValueOutOfRange);
  const std::int64_t too_low[] = {0, -32769};
  EXPECT_EQ(encode_pdo(m, too_low, f), PdoStatus::kValueOutOfRange);
  EXPECT_EQ(f.len, 3);  // untouched on error
  const std::int64_t one[] = {0};
  EXPECT_EQ(encode_pdo(m, one, f), PdoStatus::kWrongValueCount);
}

TEST(Pdo, InvalidMappingsThrowWithEntryName) {
  PdoMapping m{PdoEntry::u32(0x2000, 0), PdoEntry::u32(0x2001, 0)};
  try {
    m.add(PdoEntry::u8(0x2002, 5));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0x2002 sub 5"), std::string::npos) << e.what();
  }
  EXPECT_THROW((PdoMapping{{0x2000, 0, 0, false}}), std::invalid_argument);
  EXPECT_THROW((PdoMapping{{0x2000, 0, 33, false}}), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::drivers::canopen
