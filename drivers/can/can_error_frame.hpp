#pragma once
// Decoding of Linux SocketCAN error frames (linux/can/error.h). A raw socket with
// CAN_RAW_ERR_FILTER delivers them as frames whose can_id carries CAN_ERR_FLAG plus a bit mask of
// error classes and whose eight data bytes give the details. Here they are taken as a CanFrame
// whose `id` is that class mask (CAN_ERR_FLAG may be present or not); the decoding is pure so it
// can be tested on a machine without CAN.

#include <cstdint>
#include <optional>
#include <string>

#include "drivers/can/can_bus.hpp"
#include "drivers/can/can_frame.hpp"

namespace antisway::drivers {

// Error classes in the id (linux/can/error.h).
namespace can_error_class {
inline constexpr std::uint32_t kErrFlag = 0x20000000u;  // CAN_ERR_FLAG
inline constexpr std::uint32_t kTxTimeout = 0x001u;
inline constexpr std::uint32_t kLostArbitration = 0x002u;
inline constexpr std::uint32_t kController = 0x004u;
inline constexpr std::uint32_t kProtocol = 0x008u;
inline constexpr std::uint32_t kTransceiver = 0x010u;
inline constexpr std::uint32_t kNoAck = 0x020u;
inline constexpr std::uint32_t kBusOff = 0x040u;
inline constexpr std::uint32_t kBusError = 0x080u;
inline constexpr std::uint32_t kRestarted = 0x100u;
inline constexpr std::uint32_t kCounters = 0x200u;
inline constexpr std::uint32_t kAll = 0x1FFFFFFFu;  // CAN_ERR_MASK
}  // namespace can_error_class

// Controller status bits in data[1].
namespace can_error_controller {
inline constexpr std::uint8_t kRxOverflow = 0x01;
inline constexpr std::uint8_t kTxOverflow = 0x02;
inline constexpr std::uint8_t kRxWarning = 0x04;
inline constexpr std::uint8_t kTxWarning = 0x08;
inline constexpr std::uint8_t kRxPassive = 0x10;
inline constexpr std::uint8_t kTxPassive = 0x20;
inline constexpr std::uint8_t kActive = 0x40;
}  // namespace can_error_controller

struct CanErrorFrame {
  std::uint32_t classes = 0;  // the class mask, without CAN_ERR_FLAG

  bool tx_timeout = false;
  bool lost_arbitration = false;
  std::uint8_t lost_arbitration_bit = 0;  // data[0], 0 = unspecified
  bool controller_problem = false;
  std::uint8_t controller_status = 0;  // data[1], can_error_controller bits
  bool protocol_violation = false;
  std::uint8_t protocol_type = 0;      // data[2]
  std::uint8_t protocol_location = 0;  // data[3]
  bool transceiver_problem = false;
  std::uint8_t transceiver_status = 0;  // data[4]
  bool no_ack = false;
  bool bus_off = false;
  bool bus_error = false;
  bool restarted = false;
  std::optional<std::uint8_t> tx_error_count;  // data[6], when kCounters is set
  std::optional<std::uint8_t> rx_error_count;  // data[7], when kCounters is set

  bool rx_overflow() const { return controller_status & can_error_controller::kRxOverflow; }
  bool tx_overflow() const { return controller_status & can_error_controller::kTxOverflow; }
  bool warning() const {
    return controller_status &
           (can_error_controller::kRxWarning | can_error_controller::kTxWarning);
  }
  bool passive() const {
    return controller_status &
           (can_error_controller::kRxPassive | can_error_controller::kTxPassive);
  }
  bool back_to_active() const { return controller_status & can_error_controller::kActive; }
};

// Decodes an error frame (`frame.id` = class mask, optionally with CAN_ERR_FLAG). Bytes beyond
// frame.len read as zero, so a short frame cannot cause an out-of-range read.
CanErrorFrame decode_can_error_frame(const CanFrame& frame);

// The controller state after this error frame, starting from `before`. Bus-off wins; a restart
// or an explicit "back to active" returns to error-active; otherwise passive/warning bits, then
// the error counters (CiA/ISO 11898 thresholds 128 and 96) where the driver reports them.
BusState bus_state_after(BusState before, const CanErrorFrame& error);

// One line for a log: "bus-off; controller: tx-passive; tx_err=128 rx_err=0".
std::string describe(const CanErrorFrame& error);

// How often each error class was seen; kept by a bus.
struct CanErrorCounters {
  std::uint64_t bus_off = 0;
  std::uint64_t error_passive = 0;
  std::uint64_t error_warning = 0;
  std::uint64_t controller_problems = 0;  // any controller-class frame
  std::uint64_t controller_rx_overflow = 0;
  std::uint64_t tx_timeouts = 0;
  std::uint64_t protocol_violations = 0;
  std::uint64_t lost_arbitration = 0;
  std::uint64_t transceiver_problems = 0;
  std::uint64_t no_ack = 0;
  std::uint64_t bus_errors = 0;
  std::uint64_t restarts = 0;

  void count(const CanErrorFrame& error);
};

}  // namespace antisway::drivers
