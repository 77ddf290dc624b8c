// The slave's PDO engine (drivers/canopen/slave_pdos) against CiA 301: the predefined COB-IDs
// (0x180/0x200 + node), the abort codes of 7.5.2.35/36 for writes to the PDO objects (values
// from the spec's table, written out here), synchronous transmission every n-th SYNC, RPDO data
// that waits for the SYNC, and the length error reported once.

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "drivers/canopen/slave_pdos.hpp"

namespace antisway::drivers::canopen {
namespace {

constexpr NodeId kNode = 5;

struct Fixture {
  ObjectDictionary od;
  SlavePdos pdos{od, kNode};
  std::vector<CanFrame> sent;

  Fixture() {
    od.add(0x6041, 0, OdType::kUnsigned16, OdAccess::kRo, 0x0237, "statusword").pdo_mappable = true;
    od.add(0x6040, 0, OdType::kUnsigned16, OdAccess::kRw, 0, "controlword").pdo_mappable = true;
    od.add(0x6064, 0, OdType::kInteger32, OdAccess::kRo, -2, "position").pdo_mappable = true;
    od.add(0x2000, 0, OdType::kUnsigned8, OdAccess::kRw, 0, "not mappable");
    pdos.define(true, 1, 1, {0x60410010}, true);
    pdos.define(false, 1, 1, {0x60400010}, true);
    pdos.rebuild_all();
  }
  // A write as the SDO server makes it: the check, then the value, then the engine follows.
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::int64_t value) {
    OdEntry& e = od.at(index, sub);
    if (const std::uint32_t code = pdos.validate_write(e, value)) return code;
    e.value = value;
    pdos.on_written(e);
    return 0;
  }
  void sync() {
    pdos.transmit_sync(0, [this](const CanFrame& f) { sent.push_back(f); });
  }
};

TEST(SlavePdos, PredefinedConnectionSet) {
  Fixture f;
  EXPECT_EQ(f.pdos.tpdo_cob_id(1), 0x185u);
  EXPECT_EQ(f.pdos.rpdo_cob_id(1), 0x205u);
  EXPECT_EQ(f.pdos.tpdo_cob_id(2), 0x80000285u);  // not defined: invalid (bit 31)
  EXPECT_EQ(f.pdos.rpdo_cob_id(4), 0x80000505u);
}

TEST(SlavePdos, WriteChecksGiveTheSpecsAbortCodes) {
  Fixture f;
  EXPECT_EQ(f.write(0x1A00, 1, 0x60640020), 0x06010000u);  // mapping of a valid PDO
  EXPECT_EQ(f.write(0x1800, 1, 0x195), 0x06090030u);       // COB-ID of a valid PDO
  EXPECT_EQ(f.write(0x1800, 2, 241), 0x06090030u);         // reserved transmission type
  EXPECT_EQ(f.write(0x1800, 1, 0x20000185), 0x06090030u);  // 29-bit identifier
  ASSERT_EQ(f.write(0x1800, 1, 0x80000185), 0u);           // invalidate first
  EXPECT_EQ(f.write(0x1A00, 1, 0x60640020), 0x06010000u);  // still: sub 0 is not 0
  ASSERT_EQ(f.write(0x1A00, 0, 0), 0u);
  EXPECT_EQ(f.write(0x1A00, 1, 0x30000010), 0x06020000u);  // no such object
  EXPECT_EQ(f.write(0x1A00, 1, 0x20000008), 0x06040041u);  // not mappable
  EXPECT_EQ(f.write(0x1A00, 1, 0x60640010), 0x06040043u);  // not its full length
  ASSERT_EQ(f.write(0x1A00, 1, 0x60640020), 0u);
  ASSERT_EQ(f.write(0x1A00, 2, 0x60640020), 0u);
  ASSERT_EQ(f.write(0x1A00, 3, 0x60410010), 0u);
  EXPECT_EQ(f.write(0x1A00, 0, 3), 0x06040042u);  // 80 bits > 64
  EXPECT_EQ(f.write(0x1A00, 0, 2), 0u);
  EXPECT_EQ(f.write(0x1600, 1, 0x60410010), 0x06010000u);  // RPDO1 valid: locked too
}

// CiA 301's restricted CAN-IDs: a valid PDO may not take NMT's, an SDO's or error control's CAN-ID
// (found by fuzz_sdo_server: TPDO1 moved to 0x581 went out as the SDO server's responses of the
// wrong length). Each range's ends, written out; the same identifiers are accepted while the PDO
// stays invalid, and the neighbours outside the ranges are accepted.
TEST(SlavePdos, RestrictedCanIdsAreRefusedForAValidPdo) {
  Fixture f;
  ASSERT_EQ(f.write(0x1800, 1, 0x80000185), 0u);  // invalid first, as CiA 301 wants
  for (const std::uint32_t id : {0x000u, 0x001u, 0x07Fu, 0x101u, 0x180u, 0x581u, 0x5FFu, 0x601u,
                                 0x67Fu, 0x6E0u, 0x6FFu, 0x701u, 0x77Fu, 0x780u, 0x7FFu}) {
    EXPECT_EQ(f.write(0x1800, 1, id), 0x06090030u) << std::hex << id;
    EXPECT_EQ(f.write(0x1800, 1, 0x80000000u | id), 0u) << std::hex << id;  // still invalid: fine
  }
  for (const std::uint32_t id : {0x080u, 0x100u, 0x181u, 0x580u, 0x600u, 0x680u, 0x6DFu, 0x700u}) {
    ASSERT_EQ(f.write(0x1800, 1, 0x80000000u | id), 0u) << std::hex << id;
    EXPECT_EQ(f.write(0x1800, 1, id), 0u) << std::hex << id;
    ASSERT_EQ(f.write(0x1800, 1, 0x80000000u | id), 0u) << std::hex << id;
  }
  EXPECT_EQ(f.write(0x1400, 1, 0x80000205), 0u);  // RPDOs alike
  EXPECT_EQ(f.write(0x1400, 1, 0x605), 0x06090030u);
}

TEST(SlavePdos, SynchronousTpdoEveryNthSync) {
  Fixture f;
  f.sync();
  ASSERT_EQ(f.sent.size(), 1u);
  EXPECT_EQ(f.sent[0].id, 0x185u);
  EXPECT_EQ(f.sent[0].len, 2);
  EXPECT_EQ(f.sent[0].data[0], 0x37);  // 0x0237 little-endian
  EXPECT_EQ(f.sent[0].data[1], 0x02);
  ASSERT_EQ(f.write(0x1800, 2, 3), 0u);  // every third SYNC
  f.sent.clear();
  for (int k = 0; k < 7; ++k) f.sync();
  EXPECT_EQ(f.sent.size(), 2u);  // SYNCs 3 and 6
}

TEST(SlavePdos, RpdoWaitsForTheSyncAndLengthErrorsAreReportedOnce) {
  Fixture f;
  CanFrame rx;
  rx.id = 0x205;
  rx.len = 2;
  rx.data[0] = 0x0F;
  rx.data[1] = 0x00;
  const SlavePdos::RpdoOutcome got = f.pdos.on_frame(rx);
  EXPECT_TRUE(got.received);
  EXPECT_FALSE(got.committed);
  EXPECT_EQ(f.od.at(0x6040, 0).value, 0);  // type 1: not before the SYNC
  EXPECT_TRUE(f.pdos.commit_pending_rpdos());
  EXPECT_EQ(f.od.at(0x6040, 0).value, 0x000F);
  EXPECT_FALSE(f.pdos.commit_pending_rpdos());

  rx.len = 1;  // too short
  EXPECT_EQ(f.pdos.on_frame(rx).emcy_code, 0x8210);
  EXPECT_EQ(f.pdos.on_frame(rx).emcy_code, 0);  // once
  EXPECT_TRUE(f.pdos.on_frame(rx).length_error);
  rx.len = 2;
  EXPECT_FALSE(f.pdos.on_frame(rx).length_error);
  rx.len = 3;  // too long, after a good one: reported again
  EXPECT_EQ(f.pdos.on_frame(rx).emcy_code, 0x8220);

  rx.id = 0x206;  // not an RPDO of this node
  EXPECT_FALSE(f.pdos.on_frame(rx).received);
}

TEST(SlavePdos, EventDrivenRpdoTakesEffectAtOnce) {
  Fixture f;
  ASSERT_EQ(f.write(0x1400, 2, 255), 0u);
  CanFrame rx;
  rx.id = 0x205;
  rx.len = 2;
  rx.data[0] = 0x06;
  EXPECT_TRUE(f.pdos.on_frame(rx).committed);
  EXPECT_EQ(f.od.at(0x6040, 0).value, 6);
}

}  // namespace
}  // namespace antisway::drivers::canopen
