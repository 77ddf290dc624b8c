#pragma once
// NMT (CiA 301 7.2.8): master commands on COB-ID 0 (byte 0 command, byte 1 node id, 0 = all) and
// the node states a boot-up or heartbeat message reports on 0x700 + node.

#include <cstdint>
#include <optional>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"

namespace antisway::drivers::canopen {

enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

// The state byte of a boot-up / heartbeat message (bit 7 is the node-guarding toggle).
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

inline constexpr NodeId kAllNodes = 0;

// Throws std::invalid_argument for a node id above 127.
CanFrame nmt_command_frame(NmtCommand command, NodeId node);

struct NmtCommandMessage {
  NmtCommand command;
  NodeId node;  // 0 = all nodes
};
// For a device (or a bus monitor): the command in an NMT frame; nullopt if the frame is not a
// well-formed NMT command (id 0, 2 bytes, known command, node 0..127).
std::optional<NmtCommandMessage> parse_nmt_command(const CanFrame& frame);

CanFrame boot_up_frame(NodeId node);

// The state in a state byte (the toggle bit ignored); nullopt for values CiA 301 does not define.
std::optional<NmtState> decode_nmt_state(std::uint8_t state_byte);

const char* to_string(NmtCommand command);
const char* to_string(NmtState state);

}  // namespace antisway::drivers::canopen
