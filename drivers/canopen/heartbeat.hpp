#pragma once
// Heartbeat (CiA 301 7.2.8.3.2): a producer frame 0x700 + node with one state byte, and a
// consumer that watches nodes with per-node timeouts. Time is an argument (ns, any monotonic
// origin); nothing here reads a clock or allocates.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/nmt.hpp"

namespace antisway::drivers::canopen {

CanFrame heartbeat_frame(NodeId node, NmtState state);

// Paces a heartbeat producer (object 0x1017) from a time argument.
class HeartbeatProducer {
 public:
  HeartbeatProducer(NodeId node, std::uint64_t period_ns);
  // The frame to send now if the period has elapsed since the last one (or none was sent).
  std::optional<CanFrame> poll(std::uint64_t now_ns, NmtState state);

 private:
  NodeId node_;
  std::uint64_t period_ns_;
  std::optional<std::uint64_t> last_sent_ns_;
};

enum class HeartbeatEventKind {
  kBootUp,        // state byte 0: the node (re)started and needs commissioning
  kStateChanged,  // a new NMT state
  kTimeout,       // no heartbeat within the consumer time
  kRecovered,     // heartbeat back after a timeout
  kMalformed,     // a frame on 0x700 + node that is not a heartbeat (see reason)
};

struct HeartbeatEvent {
  HeartbeatEventKind kind;
  NodeId node;
  std::optional<NmtState> state;  // the reported state (not for kTimeout / kMalformed)
  std::uint64_t time_ns;          // frame time, or for kTimeout the deadline that passed
  const char* reason = "";        // for kMalformed
};

const char* to_string(HeartbeatEventKind kind);

struct NodeHeartbeatStatus {
  bool watched = false;
  bool seen = false;       // a heartbeat arrived since watching started
  bool timed_out = false;  // the last check found it late, and none came since
  std::optional<NmtState> state;
  std::uint64_t last_heartbeat_ns = 0;
  std::uint64_t timeout_ns = 0;
};

class HeartbeatConsumer {
 public:
  // Watches `node` with consumer time `timeout_ns` (> 0). As in CiA 301 the timer starts with
  // the first heartbeat; with `armed_at_ns` it starts at that time instead, so a node that never
  // appears is reported too. Throws std::invalid_argument for a bad node id or a zero timeout.
  void watch(NodeId node, std::uint64_t timeout_ns,
             std::optional<std::uint64_t> armed_at_ns = std::nullopt);
  void unwatch(NodeId node);

  // Feeds one received frame. Frames for unwatched nodes and other COB-IDs are ignored
  // (nullopt). Uses frame.timestamp_ns when set, otherwise now_ns.
  std::optional<HeartbeatEvent> on_frame(const CanFrame& frame, std::uint64_t now_ns);

  // Reports nodes whose heartbeat is overdue at now_ns, each once per silence, into `events`;
  // returns how many were written. Nodes that do not fit are reported by the next call.
  std::size_t check_timeouts(std::uint64_t now_ns, std::span<HeartbeatEvent> events);

  NodeHeartbeatStatus status(NodeId node) const;
  std::uint64_t malformed_frames() const { return malformed_frames_; }
  std::uint64_t timeouts() const { return timeouts_; }

 private:
  struct Entry {
    NodeHeartbeatStatus status;
    std::optional<std::uint64_t> armed_at_ns;
  };
  std::array<Entry, kMaxNodeId + 1> nodes_{};
  std::uint64_t malformed_frames_ = 0;
  std::uint64_t timeouts_ = 0;
};

}  // namespace antisway::drivers::canopen
