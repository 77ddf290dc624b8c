#include "drivers/canopen/heartbeat.hpp"

#include <stdexcept>
#include <string>

namespace antisway::drivers::canopen {

CanFrame heartbeat_frame(NodeId node, NmtState state) {
  CanFrame f;
  f.id = heartbeat_cob_id(node);
  f.len = 1;
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

HeartbeatProducer::HeartbeatProducer(NodeId node, std::uint64_t period_ns)
    : node_(node), period_ns_(period_ns) {
  if (!is_valid_node_id(node)) {
    throw std::invalid_argument("heartbeat producer: node id " + std::to_string(node) +
                                " is outside 1..127");
  }
  if (period_ns == 0) throw std::invalid_argument("heartbeat producer: period must be > 0");
}

std::optional<CanFrame> HeartbeatProducer::poll(std::uint64_t now_ns, NmtState state) {
  if (last_sent_ns_ && now_ns - *last_sent_ns_ < period_ns_) return std::nullopt;
  // Keep the grid (no drift from late polls) unless a whole period was missed.
  if (last_sent_ns_ && now_ns - *last_sent_ns_ < 2 * period_ns_) {
    last_sent_ns_ = *last_sent_ns_ + period_ns_;
  } else {
    last_sent_ns_ = now_ns;
  }
  return heartbeat_frame(node_, state);
}

const char* to_string(HeartbeatEventKind kind) {
  switch (kind) {
    case HeartbeatEventKind::kBootUp:
      return "boot-up";
    case HeartbeatEventKind::kStateChanged:
      return "state changed";
    case HeartbeatEventKind::kTimeout:
      return "heartbeat timeout";
    case HeartbeatEventKind::kRecovered:
      return "heartbeat recovered";
    case HeartbeatEventKind::kMalformed:
      return "malformed heartbeat";
  }
  return "unknown heartbeat event";
}

void HeartbeatConsumer::watch(NodeId node, std::uint64_t timeout_ns,
                              std::optional<std::uint64_t> armed_at_ns) {
  if (!is_valid_node_id(node)) {
    throw std::invalid_argument("heartbeat consumer: node id " + std::to_string(node) +
                                " is outside 1..127");
  }
  if (timeout_ns == 0) {
    throw std::invalid_argument("heartbeat consumer: timeout for node " + std::to_string(node) +
                                " must be > 0");
  }
  Entry& e = nodes_[node];
  e = Entry{};
  e.status.watched = true;
  e.status.timeout_ns = timeout_ns;
  e.armed_at_ns = armed_at_ns;
}

void HeartbeatConsumer::unwatch(NodeId node) {
  if (node <= kMaxNodeId) nodes_[node] = Entry{};
}

std::optional<HeartbeatEvent> HeartbeatConsumer::on_frame(const CanFrame& frame,
                                                          std::uint64_t now_ns) {
  if (frame.extended || (frame.id & 0x780u) != 0x700u) return std::nullopt;
  const auto node = static_cast<NodeId>(frame.id & 0x7Fu);
  if (node == 0 || !nodes_[node].status.watched) return std::nullopt;
  const std::uint64_t t = frame.timestamp_ns != 0 ? frame.timestamp_ns : now_ns;

  auto malformed = [&](const char* reason) {
    ++malformed_frames_;
    return HeartbeatEvent{HeartbeatEventKind::kMalformed, node, std::nullopt, t, reason};
  };
  // A node-guarding remote request from another master is not a heartbeat but not an error.
  if (frame.rtr) return std::nullopt;
  if (frame.len != 1) return malformed("heartbeat must have exactly 1 data byte");
  if (frame.data[0] & 0x80) return malformed("heartbeat state byte has bit 7 set");
  const std::optional<NmtState> state = decode_nmt_state(frame.data[0]);
  if (!state) return malformed("heartbeat state byte is not a CiA 301 NMT state");

  NodeHeartbeatStatus& s = nodes_[node].status;
  const bool was_timed_out = s.timed_out;
  const std::optional<NmtState> previous = s.state;
  s.seen = true;
  s.timed_out = false;
  s.state = state;
  s.last_heartbeat_ns = t;

  if (*state == NmtState::kBootUp) {
    return HeartbeatEvent{HeartbeatEventKind::kBootUp, node, state, t};
  }
  if (was_timed_out) return HeartbeatEvent{HeartbeatEventKind::kRecovered, node, state, t};
  if (previous != state) return HeartbeatEvent{HeartbeatEventKind::kStateChanged, node, state, t};
  return std::nullopt;
}

std::size_t HeartbeatConsumer::check_timeouts(std::uint64_t now_ns,
                                              std::span<HeartbeatEvent> events) {
  std::size_t n = 0;
  for (NodeId node = kMinNodeId; node <= kMaxNodeId && n < events.size(); ++node) {
    Entry& e = nodes_[node];
    NodeHeartbeatStatus& s = e.status;
    if (!s.watched || s.timed_out) continue;
    std::uint64_t since_ns;
    if (s.seen) {
      since_ns = s.last_heartbeat_ns;
    } else if (e.armed_at_ns) {
      since_ns = *e.armed_at_ns;
    } else {
      continue;
    }
    if (now_ns <= since_ns || now_ns - since_ns <= s.timeout_ns) continue;
    s.timed_out = true;
    ++timeouts_;
    events[n++] =
        HeartbeatEvent{HeartbeatEventKind::kTimeout, node, std::nullopt, since_ns + s.timeout_ns};
  }
  return n;
}

NodeHeartbeatStatus HeartbeatConsumer::status(NodeId node) const {
  return node <= kMaxNodeId ? nodes_[node].status : NodeHeartbeatStatus{};
}

}  // namespace antisway::drivers::canopen
