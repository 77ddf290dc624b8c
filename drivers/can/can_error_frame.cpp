#include "drivers/can/can_error_frame.hpp"

#include <algorithm>

namespace antisway::drivers {

namespace {

constexpr std::uint8_t kWarningThreshold = 96;   // CAN_ERROR_WARNING_THRESHOLD
constexpr std::uint8_t kPassiveThreshold = 128;  // CAN_ERROR_PASSIVE_THRESHOLD

std::uint8_t byte_or_zero(const CanFrame& frame, std::size_t i) {
  return i < frame.len && i < frame.data.size() ? frame.data[i] : 0;
}

}  // namespace

CanErrorFrame decode_can_error_frame(const CanFrame& frame) {
  namespace c = can_error_class;
  CanErrorFrame e;
  e.classes = frame.id & c::kAll & ~c::kErrFlag;
  e.tx_timeout = e.classes & c::kTxTimeout;
  e.lost_arbitration = e.classes & c::kLostArbitration;
  if (e.lost_arbitration) e.lost_arbitration_bit = byte_or_zero(frame, 0);
  e.controller_problem = e.classes & c::kController;
  if (e.controller_problem) e.controller_status = byte_or_zero(frame, 1);
  e.protocol_violation = e.classes & c::kProtocol;
  if (e.protocol_violation) {
    e.protocol_type = byte_or_zero(frame, 2);
    e.protocol_location = byte_or_zero(frame, 3);
  }
  e.transceiver_problem = e.classes & c::kTransceiver;
  if (e.transceiver_problem) e.transceiver_status = byte_or_zero(frame, 4);
  e.no_ack = e.classes & c::kNoAck;
  e.bus_off = e.classes & c::kBusOff;
  e.bus_error = e.classes & c::kBusError;
  e.restarted = e.classes & c::kRestarted;
  if (e.classes & c::kCounters) {
    e.tx_error_count = byte_or_zero(frame, 6);
    e.rx_error_count = byte_or_zero(frame, 7);
  }
  return e;
}

BusState bus_state_after(BusState before, const CanErrorFrame& error) {
  if (error.bus_off) return BusState::kBusOff;
  if (error.restarted || error.back_to_active()) return BusState::kErrorActive;
  if (error.passive()) return BusState::kErrorPassive;
  if (error.warning()) return BusState::kErrorWarning;
  if (error.tx_error_count && error.rx_error_count) {
    const std::uint8_t worst = std::max(*error.tx_error_count, *error.rx_error_count);
    if (worst >= kPassiveThreshold) return BusState::kErrorPassive;
    if (worst >= kWarningThreshold) return BusState::kErrorWarning;
    // Counters below the warning level after a warning/passive episode: recovered. (Bus-off is
    // left only through a restart.)
    if (before != BusState::kBusOff) return BusState::kErrorActive;
  }
  return before;
}

std::string describe(const CanErrorFrame& e) {
  std::string s;
  auto add = [&s](const std::string& part) {
    if (!s.empty()) s += "; ";
    s += part;
  };
  if (e.bus_off) add("bus-off");
  if (e.restarted) add("controller restarted");
  if (e.tx_timeout) add("tx timeout");
  if (e.no_ack) add("no ack on transmission");
  if (e.lost_arbitration) add("lost arbitration at bit " + std::to_string(e.lost_arbitration_bit));
  if (e.controller_problem) {
    std::string c = "controller:";
    namespace k = can_error_controller;
    const std::uint8_t st = e.controller_status;
    if (st == 0) c += " unspecified";
    if (st & k::kRxOverflow) c += " rx-overflow";
    if (st & k::kTxOverflow) c += " tx-overflow";
    if (st & k::kRxWarning) c += " rx-warning";
    if (st & k::kTxWarning) c += " tx-warning";
    if (st & k::kRxPassive) c += " rx-passive";
    if (st & k::kTxPassive) c += " tx-passive";
    if (st & k::kActive) c += " back-to-error-active";
    add(c);
  }
  if (e.protocol_violation) {
    add("protocol violation type " + std::to_string(e.protocol_type) + " location " +
        std::to_string(e.protocol_location));
  }
  if (e.transceiver_problem) add("transceiver status " + std::to_string(e.transceiver_status));
  if (e.bus_error) add("bus error");
  if (e.tx_error_count) {
    add("tx_err=" + std::to_string(*e.tx_error_count) +
        " rx_err=" + std::to_string(e.rx_error_count.value_or(0)));
  }
  if (s.empty()) s = "unspecified error";
  return s;
}

void CanErrorCounters::count(const CanErrorFrame& e) {
  if (e.bus_off) ++bus_off;
  if (e.passive()) ++error_passive;
  if (e.warning()) ++error_warning;
  if (e.controller_problem) ++controller_problems;
  if (e.rx_overflow()) ++controller_rx_overflow;
  if (e.tx_timeout) ++tx_timeouts;
  if (e.protocol_violation) ++protocol_violations;
  if (e.lost_arbitration) ++lost_arbitration;
  if (e.transceiver_problem) ++transceiver_problems;
  if (e.no_ack) ++no_ack;
  if (e.bus_error) ++bus_errors;
  if (e.restarted) ++restarts;
}

}  // namespace antisway::drivers
