// Error frames as the Linux kernel builds them (linux/can/error.h, drivers/net/can/dev), bytes
// written out literally.
#include <gtest/gtest.h>

#include "drivers/can/can_error_frame.hpp"

namespace antisway::drivers {
namespace {

CanFrame error_frame(std::uint32_t can_id, std::array<std::uint8_t, 8> data) {
  CanFrame f;
  f.id = can_id;
  f.len = 8;  // CAN_ERR_DLC
  f.data = data;
  return f;
}

TEST(CanErrorFrame, BusOff) {
  // can_bus_off(): CAN_ERR_FLAG | CAN_ERR_BUSOFF, no data.
  const auto e = decode_can_error_frame(error_frame(0x20000040, {}));
  EXPECT_TRUE(e.bus_off);
  EXPECT_EQ(e.classes, 0x40u);
  EXPECT_FALSE(e.controller_problem);
  EXPECT_EQ(bus_state_after(BusState::kErrorPassive, e), BusState::kBusOff);
  EXPECT_NE(describe(e).find("bus-off"), std::string::npos);
}

TEST(CanErrorFrame, ErrorPassiveFromControllerBitsWithCounters) {
  // can_change_state() to error-passive on TX: CAN_ERR_CRTL | CAN_ERR_CNT, data[1] = TX_PASSIVE
  // (0x20), data[6] = txerr 128, data[7] = rxerr 5.
  const auto e = decode_can_error_frame(error_frame(0x20000204, {0, 0x20, 0, 0, 0, 0, 128, 5}));
  EXPECT_TRUE(e.controller_problem);
  EXPECT_TRUE(e.passive());
  EXPECT_FALSE(e.warning());
  ASSERT_TRUE(e.tx_error_count.has_value());
  EXPECT_EQ(*e.tx_error_count, 128);
  EXPECT_EQ(*e.rx_error_count, 5);
  EXPECT_EQ(bus_state_after(BusState::kErrorActive, e), BusState::kErrorPassive);
}

TEST(CanErrorFrame, ErrorWarningOnReceive) {
  const auto e = decode_can_error_frame(error_frame(0x20000004, {0, 0x04, 0, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(e.warning());
  EXPECT_FALSE(e.tx_error_count.has_value());  // no CAN_ERR_CNT class
  EXPECT_EQ(bus_state_after(BusState::kErrorActive, e), BusState::kErrorWarning);
}

TEST(CanErrorFrame, BackToErrorActive) {
  const auto e = decode_can_error_frame(error_frame(0x20000204, {0, 0x40, 0, 0, 0, 0, 10, 0}));
  EXPECT_TRUE(e.back_to_active());
  EXPECT_EQ(bus_state_after(BusState::kErrorWarning, e), BusState::kErrorActive);
}

TEST(CanErrorFrame, RestartLeavesBusOff) {
  // can_restart(): CAN_ERR_FLAG | CAN_ERR_RESTARTED.
  const auto e = decode_can_error_frame(error_frame(0x20000100, {}));
  EXPECT_TRUE(e.restarted);
  EXPECT_EQ(bus_state_after(BusState::kBusOff, e), BusState::kErrorActive);
}

TEST(CanErrorFrame, StateFromCountersAlone) {
  // Only counters (e.g. a protocol error frame with CAN_ERR_CNT): thresholds 96 and 128.
  auto with_counts = [](std::uint8_t tx, std::uint8_t rx) {
    return decode_can_error_frame(error_frame(0x20000208, {0, 0, 0x08, 0x0A, 0, 0, tx, rx}));
  };
  EXPECT_EQ(bus_state_after(BusState::kErrorActive, with_counts(95, 0)), BusState::kErrorActive);
  EXPECT_EQ(bus_state_after(BusState::kErrorActive, with_counts(96, 0)), BusState::kErrorWarning);
  EXPECT_EQ(bus_state_after(BusState::kErrorActive, with_counts(0, 128)), BusState::kErrorPassive);
  EXPECT_EQ(bus_state_after(BusState::kErrorPassive, with_counts(10, 0)), BusState::kErrorActive);
  // Counters never take a bus-off controller back; only a restart does.
  EXPECT_EQ(bus_state_after(BusState::kBusOff, with_counts(0, 0)), BusState::kBusOff);
  const auto e = with_counts(1, 2);
  EXPECT_TRUE(e.protocol_violation);
  EXPECT_EQ(e.protocol_type, 0x08);      // CAN_ERR_PROT_BIT0
  EXPECT_EQ(e.protocol_location, 0x0A);  // CAN_ERR_PROT_LOC_DATA
}

TEST(CanErrorFrame, TxTimeoutAndOtherClasses) {
  const auto e = decode_can_error_frame(error_frame(0x200000B3, {7, 0, 0, 0, 0x04, 0, 0, 0}));
  // 0xB3 = TX_TIMEOUT | LOSTARB | TRX | BUSERROR
  EXPECT_TRUE(e.tx_timeout);
  EXPECT_TRUE(e.lost_arbitration);
  EXPECT_EQ(e.lost_arbitration_bit, 7);
  EXPECT_TRUE(e.transceiver_problem);
  EXPECT_EQ(e.transceiver_status, 0x04);  // CANH no wire
  EXPECT_TRUE(e.bus_error);
  EXPECT_FALSE(e.bus_off);
  EXPECT_EQ(bus_state_after(BusState::kErrorWarning, e), BusState::kErrorWarning);  // unchanged

  CanErrorCounters n;
  n.count(e);
  n.count(decode_can_error_frame(error_frame(0x20000004, {0, 0x01, 0, 0, 0, 0, 0, 0})));
  EXPECT_EQ(n.tx_timeouts, 1u);
  EXPECT_EQ(n.lost_arbitration, 1u);
  EXPECT_EQ(n.transceiver_problems, 1u);
  EXPECT_EQ(n.bus_errors, 1u);
  EXPECT_EQ(n.controller_problems, 1u);
  EXPECT_EQ(n.controller_rx_overflow, 1u);
  EXPECT_EQ(n.bus_off, 0u);
}

TEST(CanErrorFrame, IdWithoutFlagAndShortFrameAreSafe) {
  CanFrame f = error_frame(0x204, {0, 0x20, 0, 0, 0, 0, 200, 200});
  f.len = 2;  // counters beyond len read as zero
  const auto e = decode_can_error_frame(f);
  EXPECT_TRUE(e.passive());
  EXPECT_EQ(e.tx_error_count.value_or(99), 0);
}

TEST(CanErrorFrame, KernelSequenceIntoBusOffAndBackByRestart) {
  // What drivers/net/can/dev sends as a controller degrades, goes bus-off and is restarted.
  BusState s = BusState::kErrorActive;
  auto step = [&s](std::uint32_t id, std::array<std::uint8_t, 8> data) {
    s = bus_state_after(s, decode_can_error_frame(error_frame(id, data)));
    return s;
  };
  // can_change_state(): CRTL | CNT, data[1] = TX_WARNING, counters 96/0.
  EXPECT_EQ(step(0x20000204, {0, 0x08, 0, 0, 0, 0, 96, 0}), BusState::kErrorWarning);
  EXPECT_EQ(step(0x20000204, {0, 0x20, 0, 0, 0, 0, 128, 0}), BusState::kErrorPassive);
  EXPECT_EQ(step(0x20000040, {}), BusState::kBusOff);  // can_bus_off()
  // Bus errors with counters while bus-off do not leave it.
  EXPECT_EQ(step(0x20000288, {0, 0, 0x08, 0, 0, 0, 0, 0}), BusState::kBusOff);
  EXPECT_EQ(step(0x20000100, {}), BusState::kErrorActive);  // can_restart()
  // A controller that recovers by itself reports CAN_ERR_CRTL_ACTIVE instead of a restart.
  EXPECT_EQ(step(0x20000040, {}), BusState::kBusOff);
  EXPECT_EQ(step(0x20000004, {0, 0x40, 0, 0, 0, 0, 0, 0}), BusState::kErrorActive);
}

}  // namespace
}  // namespace antisway::drivers
