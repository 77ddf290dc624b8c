#pragma once
// CiA 301 predefined connection set: COB-ID = function code (bits 10..7) + node id (bits 6..0).

#include <cstdint>
#include <optional>

namespace antisway::drivers::canopen {

using NodeId = std::uint8_t;  // 1..127; 0 addresses all nodes in NMT commands

inline constexpr NodeId kMinNodeId = 1;
inline constexpr NodeId kMaxNodeId = 127;

constexpr bool is_valid_node_id(unsigned node) { return node >= kMinNodeId && node <= kMaxNodeId; }

// Function codes as the base COB-ID they add the node id to.
enum class FunctionCode : std::uint16_t {
  kNmt = 0x000,
  kSyncOrEmcy = 0x080,  // 0x080 alone is SYNC, 0x080 + node is EMCY
  kTime = 0x100,
  kTpdo1 = 0x180,
  kRpdo1 = 0x200,
  kTpdo2 = 0x280,
  kRpdo2 = 0x300,
  kTpdo3 = 0x380,
  kRpdo3 = 0x400,
  kTpdo4 = 0x480,
  kRpdo4 = 0x500,
  kSdoTx = 0x580,      // server -> client (responses)
  kSdoRx = 0x600,      // client -> server (requests)
  kHeartbeat = 0x700,  // also boot-up and node guarding
};

inline constexpr std::uint32_t kNmtCobId = 0x000;
inline constexpr std::uint32_t kSyncCobId = 0x080;
inline constexpr std::uint32_t kTimeCobId = 0x100;

constexpr std::uint32_t cob_id(FunctionCode function, NodeId node) {
  return static_cast<std::uint32_t>(function) + (node & 0x7Fu);
}
constexpr std::uint32_t emcy_cob_id(NodeId node) { return 0x080u + node; }
constexpr std::uint32_t sdo_request_cob_id(NodeId node) { return 0x600u + node; }
constexpr std::uint32_t sdo_response_cob_id(NodeId node) { return 0x580u + node; }
constexpr std::uint32_t heartbeat_cob_id(NodeId node) { return 0x700u + node; }
// PDO number 1..4 (the predefined connection set has four of each).
constexpr std::uint32_t tpdo_cob_id(unsigned pdo_number, NodeId node) {
  return 0x180u + 0x100u * (pdo_number - 1) + node;
}
constexpr std::uint32_t rpdo_cob_id(unsigned pdo_number, NodeId node) {
  return 0x200u + 0x100u * (pdo_number - 1) + node;
}

struct CobIdParts {
  FunctionCode function;
  NodeId node;  // 0 for NMT, SYNC and TIME
};

// Splits an 11-bit identifier by the predefined connection set; nullopt for identifiers it does
// not define (e.g. 0x081..0x0FF are EMCY, but 0x001..0x07F and node id 0 elsewhere are not).
constexpr std::optional<CobIdParts> decode_cob_id(std::uint32_t id) {
  if (id > 0x7FF) return std::nullopt;
  const auto function = static_cast<FunctionCode>(id & 0x780u);
  const auto node = static_cast<NodeId>(id & 0x7Fu);
  switch (function) {
    case FunctionCode::kNmt:
      if (node != 0) return std::nullopt;
      return CobIdParts{function, 0};
    case FunctionCode::kSyncOrEmcy:
    case FunctionCode::kTime:
      if (function == FunctionCode::kTime && node != 0) return std::nullopt;
      return CobIdParts{function, node};
    case FunctionCode::kTpdo1:
    case FunctionCode::kRpdo1:
    case FunctionCode::kTpdo2:
    case FunctionCode::kRpdo2:
    case FunctionCode::kTpdo3:
    case FunctionCode::kRpdo3:
    case FunctionCode::kTpdo4:
    case FunctionCode::kRpdo4:
    case FunctionCode::kSdoTx:
    case FunctionCode::kSdoRx:
    case FunctionCode::kHeartbeat:
      if (node == 0) return std::nullopt;
      return CobIdParts{function, node};
  }
  return std::nullopt;
}

}  // namespace antisway::drivers::canopen
