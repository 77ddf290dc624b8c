// NMT and COB-ID frames against CiA 301 (7.2.8.3.1 NMT services, 7.3.3 predefined connection set).
#include <gtest/gtest.h>

#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/nmt.hpp"

namespace antisway::drivers::canopen {
namespace {

std::array<std::uint8_t, 2> first_two(const CanFrame& f) { return {f.data[0], f.data[1]}; }

TEST(CobId, PredefinedConnectionSet) {
  EXPECT_EQ(emcy_cob_id(1), 0x081u);
  EXPECT_EQ(tpdo_cob_id(1, 1), 0x181u);
  EXPECT_EQ(tpdo_cob_id(2, 1), 0x281u);
  EXPECT_EQ(rpdo_cob_id(1, 1), 0x201u);
  EXPECT_EQ(tpdo_cob_id(4, 127), 0x4FFu);
  EXPECT_EQ(rpdo_cob_id(4, 3), 0x503u);
  EXPECT_EQ(sdo_response_cob_id(2), 0x582u);
  EXPECT_EQ(sdo_request_cob_id(2), 0x602u);
  EXPECT_EQ(heartbeat_cob_id(3), 0x703u);
  EXPECT_EQ(cob_id(FunctionCode::kTpdo3, 5), 0x385u);
  EXPECT_TRUE(is_valid_node_id(1));
  EXPECT_TRUE(is_valid_node_id(127));
  EXPECT_FALSE(is_valid_node_id(0));
  EXPECT_FALSE(is_valid_node_id(128));
}

TEST(CobId, Decode) {
  auto p = decode_cob_id(0x581);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->function, FunctionCode::kSdoTx);
  EXPECT_EQ(p->node, 1);
  p = decode_cob_id(0x080);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->function, FunctionCode::kSyncOrEmcy);
  EXPECT_EQ(p->node, 0);  // SYNC
  p = decode_cob_id(0x0FF);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->node, 127);  // EMCY of node 127
  EXPECT_TRUE(decode_cob_id(0x000));
  EXPECT_FALSE(decode_cob_id(0x005));  // NMT id with a node part is not defined
  EXPECT_FALSE(decode_cob_id(0x180));  // TPDO1 of node 0
  EXPECT_FALSE(decode_cob_id(0x700));
  EXPECT_FALSE(decode_cob_id(0x101));
  EXPECT_FALSE(decode_cob_id(0x800));  // not 11 bit
}

TEST(Nmt, CommandFrames) {
  CanFrame f = nmt_command_frame(NmtCommand::kStart, 1);
  EXPECT_EQ(f.id, 0x000u);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(first_two(f), (std::array<std::uint8_t, 2>{0x01, 0x01}));
  EXPECT_EQ(first_two(nmt_command_frame(NmtCommand::kStop, 2)),
            (std::array<std::uint8_t, 2>{0x02, 0x02}));
  EXPECT_EQ(first_two(nmt_command_frame(NmtCommand::kEnterPreOperational, 3)),
            (std::array<std::uint8_t, 2>{0x80, 0x03}));
  EXPECT_EQ(first_two(nmt_command_frame(NmtCommand::kResetNode, kAllNodes)),
            (std::array<std::uint8_t, 2>{0x81, 0x00}));
  EXPECT_EQ(first_two(nmt_command_frame(NmtCommand::kResetCommunication, 127)),
            (std::array<std::uint8_t, 2>{0x82, 0x7F}));
  EXPECT_THROW(nmt_command_frame(NmtCommand::kStart, 128), std::invalid_argument);
}

TEST(Nmt, ParseCommand) {
  CanFrame f;
  f.id = 0;
  f.len = 2;
  f.data[0] = 0x81;
  f.data[1] = 0x02;
  auto m = parse_nmt_command(f);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->command, NmtCommand::kResetNode);
  EXPECT_EQ(m->node, 2);
  f.data[0] = 0x03;  // not a command
  EXPECT_FALSE(parse_nmt_command(f));
  f.data[0] = 0x01;
  f.len = 1;
  EXPECT_FALSE(parse_nmt_command(f));
  f.len = 2;
  f.data[1] = 0x80;
  EXPECT_FALSE(parse_nmt_command(f));
}

TEST(Nmt, BootUpAndStates) {
  const CanFrame f = boot_up_frame(1);
  EXPECT_EQ(f.id, 0x701u);
  EXPECT_EQ(f.len, 1);
  EXPECT_EQ(f.data[0], 0x00);
  EXPECT_EQ(decode_nmt_state(0x00), NmtState::kBootUp);
  EXPECT_EQ(decode_nmt_state(0x04), NmtState::kStopped);
  EXPECT_EQ(decode_nmt_state(0x05), NmtState::kOperational);
  EXPECT_EQ(decode_nmt_state(0x7F), NmtState::kPreOperational);
  EXPECT_EQ(decode_nmt_state(0x85), NmtState::kOperational);  // node-guarding toggle set
  EXPECT_FALSE(decode_nmt_state(0x01));
  EXPECT_STREQ(to_string(NmtState::kPreOperational), "pre-operational");
}

}  // namespace
}  // namespace antisway::drivers::canopen
