#include "drivers/canopen/nmt.hpp"

#include <stdexcept>
#include <string>

namespace antisway::drivers::canopen {

CanFrame nmt_command_frame(NmtCommand command, NodeId node) {
  if (node > kMaxNodeId) {
    throw std::invalid_argument("NMT command: node id " + std::to_string(node) +
                                " is outside 0..127");
  }
  CanFrame f;
  f.id = kNmtCobId;
  f.len = 2;
  f.data[0] = static_cast<std::uint8_t>(command);
  f.data[1] = node;
  return f;
}

std::optional<NmtCommandMessage> parse_nmt_command(const CanFrame& frame) {
  if (frame.id != kNmtCobId || frame.extended || frame.rtr || frame.len != 2) return std::nullopt;
  const std::uint8_t cs = frame.data[0];
  switch (static_cast<NmtCommand>(cs)) {
    case NmtCommand::kStart:
    case NmtCommand::kStop:
    case NmtCommand::kEnterPreOperational:
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication:
      break;
    default:
      return std::nullopt;
  }
  if (frame.data[1] > kMaxNodeId) return std::nullopt;
  return NmtCommandMessage{static_cast<NmtCommand>(cs), frame.data[1]};
}

CanFrame boot_up_frame(NodeId node) {
  CanFrame f;
  f.id = heartbeat_cob_id(node);
  f.len = 1;
  f.data[0] = static_cast<std::uint8_t>(NmtState::kBootUp);
  return f;
}

std::optional<NmtState> decode_nmt_state(std::uint8_t state_byte) {
  switch (state_byte & 0x7F) {
    case 0x00:
      return NmtState::kBootUp;
    case 0x04:
      return NmtState::kStopped;
    case 0x05:
      return NmtState::kOperational;
    case 0x7F:
      return NmtState::kPreOperational;
    default:
      return std::nullopt;
  }
}

const char* to_string(NmtCommand command) {
  switch (command) {
    case NmtCommand::kStart:
      return "start remote node";
    case NmtCommand::kStop:
      return "stop remote node";
    case NmtCommand::kEnterPreOperational:
      return "enter pre-operational";
    case NmtCommand::kResetNode:
      return "reset node";
    case NmtCommand::kResetCommunication:
      return "reset communication";
  }
  return "unknown NMT command";
}

const char* to_string(NmtState state) {
  switch (state) {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
  }
  return "unknown NMT state";
}

}  // namespace antisway::drivers::canopen
