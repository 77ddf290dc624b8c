#include "drivers/canopen/slave_node.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/sdo_abort.hpp"

namespace antisway::drivers::canopen {

namespace abort = sdo_abort;
namespace co = drivers::canopen;

namespace {

constexpr std::uint32_t kCobIdInvalidBit = 0x80000000u;
constexpr std::uint32_t kExtendedFrameBit = 0x20000000u;
constexpr std::uint8_t kErrorHistoryLength = 8;

}  // namespace

SlaveNode::SlaveNode(CanBus& bus, NodeId node, const NodeIdentity& identity,
                     const NodeCommSettings& comm)
    : bus_(bus), id_(node), comm_(comm), sdo_(od_, node), pdos_(od_, node) {
  if (!co::is_valid_node_id(node)) {
    throw std::invalid_argument("node id " + std::to_string(node) + " is outside 1..127");
  }
  add_communication_objects(identity, comm);
  od_.set_write_validator(
      [this](const OdEntry& e, std::int64_t value) { return validate(e, value); });
  od_.set_write_observer([this](const OdEntry& e) { observe(e); });
}

void SlaveNode::add_communication_objects(const NodeIdentity& identity,
                                          const NodeCommSettings& comm) {
  using T = OdType;
  using A = OdAccess;
  od_.add(0x1000, 0, T::kUnsigned32, A::kRo, identity.device_type, "device type");
  error_register_ = &od_.add(0x1001, 0, T::kUnsigned8, A::kRo, 0, "error register");
  error_register_->pdo_mappable = true;
  // Pre-defined error field: sub 0 counts the errors, only 0 may be written (clears them).
  OdEntry& count = od_.add(0x1003, 0, T::kUnsigned8, A::kRw, 0, "number of errors");
  count.allowed = {0};
  for (std::uint8_t s = 1; s <= kErrorHistoryLength; ++s) {
    od_.add(0x1003, s, T::kUnsigned32, A::kRo, 0, "standard error field");
  }
  od_.add(0x1005, 0, T::kUnsigned32, A::kRo, co::kSyncCobId, "COB-ID SYNC");
  od_.add(0x1006, 0, T::kUnsigned32, A::kRw, comm.cycle_period_us,
          "communication cycle period (us)");
  od_.add_string(0x1008, 0, A::kConst, identity.device_name, "manufacturer device name");
  od_.add_string(0x1009, 0, A::kConst, identity.hardware_version, "hardware version");
  od_.add_string(0x100A, 0, A::kConst, identity.software_version, "software version");
  od_.add(0x1014, 0, T::kUnsigned32, A::kRw, co::emcy_cob_id(id_), "COB-ID EMCY");
  od_.add(0x1016, 0, T::kUnsigned8, A::kConst, 1, "consumer heartbeat: entries");
  const std::uint32_t consumer =
      comm.master_node == 0 || comm.master_heartbeat_timeout_ms == 0
          ? 0u
          : (std::uint32_t{comm.master_node} << 16) | comm.master_heartbeat_timeout_ms;
  od_.add(0x1016, 1, T::kUnsigned32, A::kRw, consumer, "consumer heartbeat time");
  od_.add(0x1017, 0, T::kUnsigned16, A::kRw, comm.heartbeat_producer_ms,
          "producer heartbeat time (ms)");
  od_.add(0x1018, 0, T::kUnsigned8, A::kConst, 4, "identity: entries");
  od_.add(0x1018, 1, T::kUnsigned32, A::kRo, identity.vendor_id, "vendor-ID");
  od_.add(0x1018, 2, T::kUnsigned32, A::kRo, identity.product_code, "product code");
  od_.add(0x1018, 3, T::kUnsigned32, A::kRo, identity.revision, "revision number");
  od_.add(0x1018, 4, T::kUnsigned32, A::kRo, identity.serial, "serial number");
  od_.add(0x1029, 0, T::kUnsigned8, A::kConst, 1, "error behaviour: entries");
  od_.add(0x1029, 1, T::kUnsigned8, A::kRw, 0, "communication error behaviour").allowed = {0, 1, 2};
}

void SlaveNode::define_tpdo(unsigned pdo_number, std::initializer_list<std::uint32_t> mapping,
                            bool valid) {
  require_setup_not_finished();
  pdos_.define(true, pdo_number, comm_.tpdo_transmission_type, mapping, valid);
  pdos_.set_default_event_timer_ms(pdo_number, comm_.tpdo_event_timer_ms);
}

void SlaveNode::define_rpdo(unsigned pdo_number, std::uint8_t transmission_type,
                            std::initializer_list<std::uint32_t> mapping, bool valid) {
  require_setup_not_finished();
  pdos_.define(false, pdo_number, transmission_type, mapping, valid);
}

void SlaveNode::require_setup_not_finished() const {
  if (setup_finished_) throw std::logic_error("define PDO: after finish_setup()");
}

void SlaveNode::finish_setup() {
  setup_finished_ = true;
  pdos_.rebuild_all();
}

std::uint32_t SlaveNode::tpdo_cob_id(unsigned pdo_number) const {
  return pdos_.tpdo_cob_id(pdo_number);
}

std::uint32_t SlaveNode::rpdo_cob_id(unsigned pdo_number) const {
  return pdos_.rpdo_cob_id(pdo_number);
}

std::uint32_t SlaveNode::validate(const OdEntry& e, std::int64_t value) {
  if (const std::uint32_t code = pdos_.validate_write(e, value)) return code;
  if (e.index == 0x1016 && e.subindex == 1) {
    const auto node = static_cast<unsigned>((value >> 16) & 0xFF);
    if (node > co::kMaxNodeId || (value >> 24) != 0) return abort::kInvalidValue;
  }
  if (e.index == 0x1014 && (value & kExtendedFrameBit)) return abort::kInvalidValue;
  return validate_write(e, value);
}

void SlaveNode::observe(const OdEntry& e) {
  if (SlavePdos::is_pdo_object(e.index)) {
    pdos_.on_written(e);
  } else if (e.index == 0x1016 || e.index == 0x1017) {
    configure_heartbeats(now_ns_);
  } else if (e.index == 0x1003 && e.subindex == 0) {
    for (std::uint8_t s = 1; s <= kErrorHistoryLength; ++s) od_.at(0x1003, s).value = 0;
  }
  on_object_written(e);
}

void SlaveNode::configure_heartbeats(std::uint64_t now_ns) {
  const auto period_ms = static_cast<std::uint64_t>(od_.at(0x1017, 0).value);
  const std::uint64_t period_ns = period_ms * 1'000'000u;
  if (period_ns != heartbeat_period_ns_) {
    heartbeat_period_ns_ = period_ns;
    next_heartbeat_ns_ = now_ns + period_ns;
  }
  const auto consumer = static_cast<std::uint32_t>(od_.at(0x1016, 1).value);
  const auto master = static_cast<NodeId>((consumer >> 16) & 0x7F);
  const std::uint64_t timeout_ns = std::uint64_t{consumer & 0xFFFFu} * 1'000'000u;
  if (watched_master_ != 0) master_heartbeat_.unwatch(watched_master_);
  watched_master_ = 0;
  if (master != 0 && timeout_ns != 0) {
    // As in CiA 301 the consumer starts with the master's first heartbeat.
    master_heartbeat_.watch(master, timeout_ns);
    watched_master_ = master;
  }
}

bool SlaveNode::send(const CanFrame& frame) {
  if (silent_ || disconnected_) {
    ++counters_.silent_drops;
    return false;
  }
  if (bus_.send(frame) != drivers::SendResult::kSent) {
    ++counters_.sends_refused;
    return false;
  }
  ++counters_.frames_sent;
  return true;
}

void SlaveNode::power_on(std::uint64_t now_ns) {
  now_ns_ = now_ns;
  reset_communication(now_ns);
}

void SlaveNode::reset_communication(std::uint64_t now_ns) {
  od_.restore_defaults(0x1000, 0x1FFF);
  pdos_.rebuild_all();
  sdo_.reset();
  heartbeat_period_ns_ = 0;
  master_heartbeat_ = co::HeartbeatConsumer{};
  watched_master_ = 0;
  configure_heartbeats(now_ns);
  send(co::boot_up_frame(id_));
  nmt_state_ = NmtState::kPreOperational;
  spdlog::info("node {}: boot-up, pre-operational", id_);
}

void SlaveNode::handle_nmt(const CanFrame& frame, std::uint64_t now_ns) {
  const auto cmd = co::parse_nmt_command(frame);
  if (!cmd || (cmd->node != co::kAllNodes && cmd->node != id_)) return;
  const NmtState before = nmt_state_;
  switch (cmd->command) {
    case co::NmtCommand::kStart:
      nmt_state_ = NmtState::kOperational;
      break;
    case co::NmtCommand::kStop:
      nmt_state_ = NmtState::kStopped;
      break;
    case co::NmtCommand::kEnterPreOperational:
      nmt_state_ = NmtState::kPreOperational;
      break;
    case co::NmtCommand::kResetNode:
      od_.restore_defaults(0x2000, 0xFFFF);
      on_reset_application();
      reset_communication(now_ns);
      return;
    case co::NmtCommand::kResetCommunication:
      reset_communication(now_ns);
      return;
  }
  if (nmt_state_ != before) {
    pdos_.restart_transmission();
    spdlog::info("node {}: NMT {} -> {}", id_, co::to_string(before), co::to_string(nmt_state_));
  }
}

void SlaveNode::on_frame(const CanFrame& frame, std::uint64_t now_ns) {
  now_ns_ = now_ns;
  if (disconnected_) {
    ++counters_.disconnected_drops;
    return;
  }
  if (frame.extended) return;
  if (frame.id == co::kNmtCobId) {
    handle_nmt(frame, now_ns);
    return;
  }
  if (frame.id == co::sdo_request_cob_id(id_)) {
    if (nmt_state_ != NmtState::kPreOperational && nmt_state_ != NmtState::kOperational) return;
    CanFrame response;
    if (sdo_.on_request(frame, response)) send(response);
    return;
  }
  if (watched_master_ != 0 && frame.id == co::heartbeat_cob_id(watched_master_)) {
    CanFrame f = frame;
    f.timestamp_ns = 0;  // judge by our own clock: the sender's may have another origin
    master_heartbeat_.on_frame(f, now_ns);
    return;
  }
  if (nmt_state_ != NmtState::kOperational) return;
  const SlavePdos::RpdoOutcome rpdo = pdos_.on_frame(frame, now_ns);
  if (!rpdo.received) return;
  ++counters_.rpdos_received;
  if (rpdo.length_error) ++counters_.rpdo_length_errors;
  if (rpdo.emcy_code != 0) send_emcy(rpdo.emcy_code, error_register::kCommunication);
  if (rpdo.committed) on_rpdo_committed();
}

void SlaveNode::on_sync() {
  if (disconnected_) {
    ++counters_.disconnected_drops;
    return;
  }
  ++counters_.syncs;
  if (pdos_.commit_pending_rpdos()) on_rpdo_committed();
}

void SlaveNode::send_tpdo(const CanFrame& frame) {
  if (send(frame)) ++counters_.tpdos_sent;
}

void SlaveNode::transmit_sync_pdos() {
  if (nmt_state_ != NmtState::kOperational || disconnected_) return;  // the SYNC never came
  pdos_.transmit_sync(now_ns_, [this](const CanFrame& f) { send_tpdo(f); });
}

void SlaveNode::poll(std::uint64_t now_ns) {
  now_ns_ = now_ns;
  if (heartbeat_period_ns_ != 0 && now_ns >= next_heartbeat_ns_ &&
      nmt_state_ != NmtState::kBootUp) {
    if (send(co::heartbeat_frame(id_, nmt_state_))) ++counters_.heartbeats_sent;
    next_heartbeat_ns_ += heartbeat_period_ns_;
    if (next_heartbeat_ns_ <= now_ns) next_heartbeat_ns_ = now_ns + heartbeat_period_ns_;
  }
  std::array<co::HeartbeatEvent, 1> events{};
  if (master_heartbeat_.check_timeouts(now_ns, events) > 0) {
    ++counters_.master_heartbeat_timeouts;
    spdlog::warn("node {}: heartbeat of master node {} lost", id_, events[0].node);
    on_heartbeat_lost(now_ns);
    const auto behaviour = od_.at(0x1029, 1).value;
    if (nmt_state_ == NmtState::kOperational && behaviour == 0) {
      nmt_state_ = NmtState::kPreOperational;
    } else if (behaviour == 2) {
      nmt_state_ = NmtState::kStopped;
    }
  }
  if (nmt_state_ != NmtState::kOperational) {
    pdos_.disarm_rpdo_deadlines();  // no RPDO is expected outside operational
    return;
  }
  if (const unsigned rpdo = pdos_.check_rpdo_deadlines(now_ns); rpdo != 0) {
    ++counters_.rpdo_timeouts;
    spdlog::warn("node {}: RPDO{} deadline passed", id_, rpdo);
    send_emcy(0x8250, error_register::kCommunication);  // CiA 301: RPDO timeout
    on_rpdo_timeout(rpdo, now_ns);
  }
  pdos_.transmit_events(now_ns, [this](const CanFrame& f) { send_tpdo(f); });
}

void SlaveNode::on_heartbeat_lost(std::uint64_t /*now_ns*/) {
  send_emcy(0x8130, error_register::kCommunication);
}

void SlaveNode::record_error(std::uint16_t code) {
  // Newest first in sub 1, as CiA 301 describes the pre-defined error field.
  for (std::uint8_t s = kErrorHistoryLength; s > 1; --s) {
    od_.at(0x1003, s).value = od_.at(0x1003, static_cast<std::uint8_t>(s - 1)).value;
  }
  od_.at(0x1003, 1).value = code;
  OdEntry& count = od_.at(0x1003, 0);
  if (count.value < kErrorHistoryLength) ++count.value;
}

void SlaveNode::send_emcy(std::uint16_t code, std::uint8_t register_bits,
                          const std::array<std::uint8_t, 5>& vendor) {
  error_register_->value |= error_register::kGeneric | register_bits;
  record_error(code);
  if (nmt_state_ != NmtState::kPreOperational && nmt_state_ != NmtState::kOperational) return;
  const auto cob = static_cast<std::uint32_t>(od_.at(0x1014, 0).value);
  if (cob & kCobIdInvalidBit) return;
  CanFrame f = co::emcy_frame(id_, code, static_cast<std::uint8_t>(error_register_->value), vendor);
  f.id = cob & 0x7FFu;
  if (send(f)) ++counters_.emcys_sent;
  spdlog::warn("node {}: EMCY 0x{:04X} ({})", id_, code, co::emcy_error_code_text(code));
}

void SlaveNode::send_error_reset() {
  error_register_->value = 0;
  if (nmt_state_ != NmtState::kPreOperational && nmt_state_ != NmtState::kOperational) return;
  const auto cob = static_cast<std::uint32_t>(od_.at(0x1014, 0).value);
  if (cob & kCobIdInvalidBit) return;
  CanFrame f = co::emcy_frame(id_, 0x0000, 0);
  f.id = cob & 0x7FFu;
  if (send(f)) ++counters_.emcys_sent;
}

}  // namespace antisway::drivers::canopen
