// What can be checked without CAN in the kernel: id/filter encoding against linux/can.h and the
// errors for bad interfaces. Frame traffic on a real socket is tested on vcan.
#include <gtest/gtest.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <string>

#include "drivers/can/socketcan_bus.hpp"

namespace antisway::drivers {
namespace {

TEST(SocketCanBus, IdEncoding) {
  CanFrame f;
  f.id = 0x601;
  EXPECT_EQ(to_socketcan_id(f), 0x601u);
  f.rtr = true;
  EXPECT_EQ(to_socketcan_id(f), 0x40000601u);  // CAN_RTR_FLAG
  f.rtr = false;
  f.extended = true;
  f.id = 0x18FF1234;
  EXPECT_EQ(to_socketcan_id(f), 0x98FF1234u);  // CAN_EFF_FLAG

  CanFrame back;
  EXPECT_FALSE(from_socketcan_id(0x98FF1234u, back));
  EXPECT_TRUE(back.extended);
  EXPECT_EQ(back.id, 0x18FF1234u);
  EXPECT_FALSE(from_socketcan_id(0x40000701u, back));
  EXPECT_TRUE(back.rtr);
  EXPECT_FALSE(back.extended);
  EXPECT_EQ(back.id, 0x701u);
  EXPECT_TRUE(from_socketcan_id(0x20000040u, back));  // CAN_ERR_FLAG | CAN_ERR_BUSOFF
  EXPECT_EQ(back.id, 0x40u);
}

TEST(SocketCanBus, FilterEncoding) {
  std::uint32_t id = 0, mask = 0;
  to_socketcan_filter(CanFilter::exact(0x181), id, mask);
  EXPECT_EQ(id, 0x181u);
  EXPECT_EQ(mask, 0x800007FFu);  // CAN_EFF_FLAG | CAN_SFF_MASK: 11-bit frames only
  to_socketcan_filter(CanFilter{0x18FF0000, 0x1FFF0000, true, true}, id, mask);
  EXPECT_EQ(id, 0x98FF0000u);
  EXPECT_EQ(mask, 0x9FFF0000u);
  to_socketcan_filter(CanFilter{}, id, mask);
  EXPECT_EQ(id, 0u);
  EXPECT_EQ(mask, 0x80000000u);  // all 11-bit frames
}

TEST(SocketCanBus, NonExistentInterfaceThrowsClearError) {
  try {
    SocketCanBus bus("nosuchcan7");
    FAIL() << "opened a non-existent interface";
  } catch (const SocketCanError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'nosuchcan7'"), std::string::npos) << what;
    EXPECT_NE(what.find("no such network interface"), std::string::npos) << what;
    EXPECT_EQ(e.code().value(), ENODEV) << what;
  }
}

TEST(SocketCanBus, InterfaceThatIsNotCanThrowsClearError) {
  // "lo" exists everywhere but is no CAN interface: without AF_CAN the socket fails with
  // EAFNOSUPPORT, with AF_CAN the bind fails with ENODEV. Either way the name is in the message.
  try {
    SocketCanBus bus("lo");
    FAIL() << "opened lo as a CAN bus";
  } catch (const SocketCanError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'lo'"), std::string::npos) << what;
    EXPECT_TRUE(e.code().value() == EAFNOSUPPORT || e.code().value() == ENODEV) << what;
    if (e.code().value() == EAFNOSUPPORT) {
      EXPECT_NE(what.find("AF_CAN"), std::string::npos) << what;
    }
  }
}

TEST(SocketCanBus, InvalidInterfaceNameThrows) {
  EXPECT_THROW(SocketCanBus(""), SocketCanError);
  EXPECT_THROW(SocketCanBus("a_name_longer_than_ifnamsiz"), SocketCanError);
}

TEST(SocketCanBus, CanRestartRequestBytes) {
  // `ip link set can0 type can restart` as bytes (x86, little-endian): nlmsghdr, ifinfomsg,
  // IFLA_LINKINFO(18) { IFLA_INFO_KIND(1) "can", IFLA_INFO_DATA(2) { IFLA_CAN_RESTART(7) u32 1 } }.
  const std::array<std::uint8_t, 56> expected = {
      56, 0, 0,  0,                    // nlmsg_len
      16, 0,                           // RTM_NEWLINK
      5,  0,                           // NLM_F_REQUEST | NLM_F_ACK
      7,  0, 0,  0,                    // seq
      0,  0, 0,  0,                    // pid: the kernel
      0,  0, 0,  0,                    // ifi_family AF_UNSPEC, pad, ifi_type
      5,  0, 0,  0,                    // ifi_index
      0,  0, 0,  0,                    // ifi_flags
      0,  0, 0,  0,                    // ifi_change
      24, 0, 18, 0,                    // IFLA_LINKINFO, 4 + 8 + 12
      8,  0, 1,  0, 'c', 'a', 'n', 0,  // IFLA_INFO_KIND "can"
      12, 0, 2,  0,                    // IFLA_INFO_DATA, 4 + 8
      8,  0, 7,  0, 1,   0,   0,   0,  // IFLA_CAN_RESTART = 1
  };
  std::array<std::uint8_t, 64> out;
  out.fill(0xEE);
  ASSERT_EQ(build_can_restart_request(5, 7, out), 56u);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(out[i], expected[i]) << "byte " << i;
  }
  EXPECT_EQ(out[56], 0xEE);  // nothing written past the message
  std::array<std::uint8_t, 55> small{};
  EXPECT_EQ(build_can_restart_request(5, 7, small), 0u);
}

TEST(SocketCanBus, CanRestartAnswerTexts) {
  EXPECT_NE(std::string(can_restart_answer_text(0)).find("accepted"), std::string::npos);
  EXPECT_NE(std::string(can_restart_answer_text(EOPNOTSUPP)).find("EOPNOTSUPP"), std::string::npos);
  EXPECT_NE(std::string(can_restart_answer_text(EINVAL)).find("restart-ms"), std::string::npos);
  EXPECT_NE(std::string(can_restart_answer_text(EPERM)).find("CAP_NET_ADMIN"), std::string::npos);
  EXPECT_NE(std::string(can_restart_answer_text(EBUSY)).find("not bus-off"), std::string::npos);
  EXPECT_NE(std::string(can_restart_answer_text(E2BIG)).find("refused"), std::string::npos);
}

}  // namespace
}  // namespace antisway::drivers
