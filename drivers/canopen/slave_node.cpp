#include "drivers/canopen/slave_node.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/sdo_abort.hpp"

namespace antisway::drivers::canopen {

namespace abort = sdo_abort;
namespace co = drivers::canopen;

namespace {

constexpr std::uint32_t kPdoInvalidBit = 0x80000000u;
constexpr std::uint32_t kPdoNoRtrBit = 0x40000000u;
constexpr std::uint32_t kExtendedFrameBit = 0x20000000u;
constexpr std::uint16_t kRpdoCommBase = 0x1400, kRpdoMapBase = 0x1600;
constexpr std::uint16_t kTpdoCommBase = 0x1800, kTpdoMapBase = 0x1A00;
constexpr std::uint8_t kErrorHistoryLength = 8;

bool is_pdo_comm(std::uint16_t index) {
  return (index >= kRpdoCommBase && index < kRpdoCommBase + SlaveNode::kPdoCount) ||
         (index >= kTpdoCommBase && index < kTpdoCommBase + SlaveNode::kPdoCount);
}
bool is_pdo_map(std::uint16_t index) {
  return (index >= kRpdoMapBase && index < kRpdoMapBase + SlaveNode::kPdoCount) ||
         (index >= kTpdoMapBase && index < kTpdoMapBase + SlaveNode::kPdoCount);
}
bool is_tpdo_index(std::uint16_t index) { return index >= kTpdoCommBase; }
std::uint16_t comm_index_of(std::uint16_t index) {
  return is_pdo_map(index) ? static_cast<std::uint16_t>(index - 0x200) : index;
}
std::uint16_t map_index_of(std::uint16_t index) {
  return is_pdo_comm(index) ? static_cast<std::uint16_t>(index + 0x200) : index;
}

}  // namespace

SlaveNode::SlaveNode(CanBus& bus, NodeId node, const NodeIdentity& identity,
                     const NodeCommSettings& comm)
    : bus_(bus), id_(node), comm_(comm), sdo_(od_, node) {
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
  for (unsigned n = 0; n < kPdoCount; ++n) {
    add_pdo_objects(static_cast<std::uint16_t>(kRpdoCommBase + n),
                    static_cast<std::uint16_t>(kRpdoMapBase + n), false,
                    kPdoInvalidBit | co::rpdo_cob_id(n + 1, id_));
    add_pdo_objects(static_cast<std::uint16_t>(kTpdoCommBase + n),
                    static_cast<std::uint16_t>(kTpdoMapBase + n), true,
                    kPdoInvalidBit | co::tpdo_cob_id(n + 1, id_));
  }
}

void SlaveNode::add_pdo_objects(std::uint16_t comm_index, std::uint16_t map_index, bool transmit,
                                std::uint32_t default_cob_id) {
  using T = OdType;
  using A = OdAccess;
  // TPDO: sub 1 COB-ID, 2 transmission type, 3 inhibit time (100 us), 5 event timer (ms); sub 4
  // is reserved in CiA 301 and absent here. RPDO: sub 1 and 2.
  od_.add(comm_index, 0, T::kUnsigned8, A::kConst, transmit ? 5 : 2, "highest sub-index");
  od_.add(comm_index, 1, T::kUnsigned32, A::kRw, default_cob_id, "COB-ID");
  od_.add(comm_index, 2, T::kUnsigned8, A::kRw, transmit ? 1 : 1, "transmission type");
  if (transmit) {
    od_.add(comm_index, 3, T::kUnsigned16, A::kRw, 0, "inhibit time (100 us)");
    od_.add(comm_index, 5, T::kUnsigned16, A::kRw, 0, "event timer (ms)");
  }
  od_.add(map_index, 0, T::kUnsigned8, A::kRw, 0, "number of mapped objects").max =
      kMaxMappedObjects;
  for (std::uint8_t s = 1; s <= kMaxMappedObjects; ++s) {
    od_.add(map_index, s, T::kUnsigned32, A::kRw, 0, "mapped object");
  }
}

void SlaveNode::define_pdo(bool transmit, unsigned pdo_number, std::uint8_t transmission_type,
                           std::initializer_list<std::uint32_t> mapping, bool valid) {
  if (setup_finished_ || pdo_number < 1 || pdo_number > kPdoCount ||
      mapping.size() > kMaxMappedObjects) {
    throw std::logic_error("define PDO: bad PDO number or mapping, or after finish_setup()");
  }
  const auto comm =
      static_cast<std::uint16_t>((transmit ? kTpdoCommBase : kRpdoCommBase) + pdo_number - 1);
  const auto map = static_cast<std::uint16_t>(comm + 0x200);
  const std::uint32_t cob =
      transmit ? co::tpdo_cob_id(pdo_number, id_) : co::rpdo_cob_id(pdo_number, id_);
  auto set_default = [](OdEntry& e, std::int64_t v) { e.value = e.default_value = v; };
  set_default(od_.at(comm, 1), valid ? cob : (cob | kPdoInvalidBit));
  set_default(od_.at(comm, 2), transmission_type);
  std::uint8_t sub = 1;
  for (std::uint32_t m : mapping) set_default(od_.at(map, sub++), m);
  set_default(od_.at(map, 0), static_cast<std::int64_t>(mapping.size()));
}

void SlaveNode::define_tpdo(unsigned pdo_number, std::initializer_list<std::uint32_t> mapping,
                            bool valid) {
  define_pdo(true, pdo_number, comm_.tpdo_transmission_type, mapping, valid);
  OdEntry& timer = od_.at(static_cast<std::uint16_t>(kTpdoCommBase + pdo_number - 1), 5);
  timer.value = timer.default_value = comm_.tpdo_event_timer_ms;
}

void SlaveNode::define_rpdo(unsigned pdo_number, std::uint8_t transmission_type,
                            std::initializer_list<std::uint32_t> mapping, bool valid) {
  define_pdo(false, pdo_number, transmission_type, mapping, valid);
}

void SlaveNode::finish_setup() {
  setup_finished_ = true;
  rebuild_all_pdos();
}

void SlaveNode::rebuild_all_pdos() {
  for (unsigned n = 0; n < kPdoCount; ++n) {
    rpdos_[n].transmit = false;
    tpdos_[n].transmit = true;
    rebuild_pdo(rpdos_[n], static_cast<std::uint16_t>(kRpdoCommBase + n),
                static_cast<std::uint16_t>(kRpdoMapBase + n));
    rebuild_pdo(tpdos_[n], static_cast<std::uint16_t>(kTpdoCommBase + n),
                static_cast<std::uint16_t>(kTpdoMapBase + n));
  }
}

// Not in the 1 kHz path: runs when the master writes a PDO parameter.
void SlaveNode::rebuild_pdo(PdoChannel& ch, std::uint16_t comm_index, std::uint16_t map_index) {
  const auto cob = static_cast<std::uint32_t>(od_.at(comm_index, 1).value);
  ch.cob_id = cob & 0x7FFu;
  ch.transmission_type = static_cast<std::uint8_t>(od_.at(comm_index, 2).value);
  if (ch.transmit) {
    ch.inhibit_ns = static_cast<std::uint64_t>(od_.at(comm_index, 3).value) * 100'000u;
    ch.event_timer_ns = static_cast<std::uint64_t>(od_.at(comm_index, 5).value) * 1'000'000u;
  }
  ch.mapping = co::PdoMapping{};
  ch.objects.fill(nullptr);
  const auto count = static_cast<std::uint8_t>(od_.at(map_index, 0).value);
  bool ok = true;
  for (std::uint8_t s = 1; s <= count; ++s) {
    const auto value = static_cast<std::uint32_t>(od_.at(map_index, s).value);
    OdEntry* object =
        od_.find(static_cast<std::uint16_t>(value >> 16), static_cast<std::uint8_t>(value >> 8));
    if (object == nullptr) {
      ok = false;
      break;
    }
    ch.mapping.add(co::PdoEntry::from_mapping_value(value, od_type_is_signed(object->type)));
    ch.objects[s - 1u] = object;
  }
  ch.valid = ok && (cob & kPdoInvalidBit) == 0;
  ch.sync_count = 0;
  ch.pending = false;
  ch.sent_once = false;
  ch.length_error_reported = false;
}

std::uint32_t SlaveNode::tpdo_cob_id(unsigned pdo_number) const {
  const OdEntry* e = od_.find(static_cast<std::uint16_t>(kTpdoCommBase + pdo_number - 1), 1);
  return e ? static_cast<std::uint32_t>(e->value) : 0;
}

std::uint32_t SlaveNode::rpdo_cob_id(unsigned pdo_number) const {
  const OdEntry* e = od_.find(static_cast<std::uint16_t>(kRpdoCommBase + pdo_number - 1), 1);
  return e ? static_cast<std::uint32_t>(e->value) : 0;
}

std::uint32_t SlaveNode::validate(const OdEntry& e, std::int64_t value) {
  if (is_pdo_comm(e.index) || is_pdo_map(e.index)) {
    if (const std::uint32_t code = validate_pdo_write(e, value)) return code;
  }
  if (e.index == 0x1016 && e.subindex == 1) {
    const auto node = static_cast<unsigned>((value >> 16) & 0xFF);
    if (node > co::kMaxNodeId || (value >> 24) != 0) return abort::kInvalidValue;
  }
  if (e.index == 0x1014 && (value & kExtendedFrameBit)) return abort::kInvalidValue;
  return validate_write(e, value);
}

std::uint32_t SlaveNode::validate_pdo_write(const OdEntry& e, std::int64_t value) {
  const bool transmit = is_tpdo_index(e.index);
  const std::uint16_t comm = comm_index_of(e.index);
  const std::uint16_t map = map_index_of(e.index);
  const auto cob = static_cast<std::uint32_t>(od_.at(comm, 1).value);
  const bool valid_now = (cob & kPdoInvalidBit) == 0;
  if (is_pdo_comm(e.index)) {
    if (e.subindex == 1) {
      const auto v = static_cast<std::uint32_t>(value);
      if (v & kExtendedFrameBit) return abort::kInvalidValue;  // 11-bit identifiers only
      // CiA 301: the COB-ID of a valid PDO cannot change; set bit 31 first.
      if (valid_now && !(v & kPdoInvalidBit) && (v & 0x7FFu) != (cob & 0x7FFu)) {
        return abort::kInvalidValue;
      }
      (void)kPdoNoRtrBit;  // accepted either way: the simulated nodes never answer RTRs
    } else if (e.subindex == 2) {
      const bool ok = value <= 240 || value == 254 || value == 255 ||
                      (transmit && (value == 252 || value == 253));
      if (!ok) return abort::kInvalidValue;
    }
    return 0;
  }
  // Mapping object.
  if (valid_now) return abort::kUnsupportedAccess;
  if (e.subindex == 0) {
    std::size_t bits = 0;
    for (std::uint8_t s = 1; s <= value; ++s) {
      const auto m = static_cast<std::uint32_t>(od_.at(map, s).value);
      const OdEntry* object =
          od_.find(static_cast<std::uint16_t>(m >> 16), static_cast<std::uint8_t>(m >> 8));
      if (object == nullptr) return abort::kCannotBeMapped;
      bits += m & 0xFFu;
    }
    return bits > 64 ? abort::kPdoLengthExceeded : 0;
  }
  if (od_.at(map, 0).value != 0) return abort::kUnsupportedAccess;
  const auto m = static_cast<std::uint32_t>(value);
  if (m == 0) return 0;  // clearing an entry
  const auto index = static_cast<std::uint16_t>(m >> 16);
  const auto sub = static_cast<std::uint8_t>(m >> 8);
  const OdEntry* object = od_.find(index, sub);
  if (object == nullptr) return abort::kObjectDoesNotExist;
  const bool direction_ok = transmit ? object->readable() : object->writable();
  if (!object->pdo_mappable || !direction_ok) return abort::kCannotBeMapped;
  if ((m & 0xFFu) != object->bit_length()) return abort::kParameterIncompatibility;
  return 0;
}

void SlaveNode::observe(const OdEntry& e) {
  if (is_pdo_comm(e.index) || is_pdo_map(e.index)) {
    const std::uint16_t comm = comm_index_of(e.index);
    const unsigned n = comm & 0x3u;
    PdoChannel& ch = is_tpdo_index(e.index) ? tpdos_[n] : rpdos_[n];
    rebuild_pdo(ch, comm, map_index_of(e.index));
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
  rebuild_all_pdos();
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
    for (PdoChannel& ch : tpdos_) {
      ch.sync_count = 0;
      ch.sent_once = false;
    }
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
  for (PdoChannel& ch : rpdos_) {
    if (ch.valid && frame.id == ch.cob_id) {
      handle_rpdo(ch, frame);
      return;
    }
  }
}

void SlaveNode::handle_rpdo(PdoChannel& ch, const CanFrame& frame) {
  ++counters_.rpdos_received;
  std::span<std::int64_t> values(ch.values.data(), ch.mapping.size());
  const co::PdoStatus status = co::decode_pdo(ch.mapping, frame, values);
  if (status == co::PdoStatus::kFrameTooShort || status == co::PdoStatus::kFrameTooLong) {
    ++counters_.rpdo_length_errors;
    if (!ch.length_error_reported) {
      ch.length_error_reported = true;
      send_emcy(status == co::PdoStatus::kFrameTooShort ? 0x8210 : 0x8220,
                error_register::kCommunication);
    }
    return;
  }
  if (status != co::PdoStatus::kOk) return;
  ch.length_error_reported = false;
  if (ch.transmission_type <= 240) {
    ch.pending = true;  // takes effect at the next SYNC
  } else {
    commit_rpdo(ch);
    on_rpdo_committed();
  }
}

void SlaveNode::commit_rpdo(PdoChannel& ch) {
  for (std::size_t i = 0; i < ch.mapping.size(); ++i) ch.objects[i]->value = ch.values[i];
  ch.pending = false;
}

void SlaveNode::on_sync() {
  if (disconnected_) {
    ++counters_.disconnected_drops;
    return;
  }
  ++counters_.syncs;
  bool any = false;
  for (PdoChannel& ch : rpdos_) {
    if (ch.pending) {
      commit_rpdo(ch);
      any = true;
    }
  }
  if (any) on_rpdo_committed();
}

bool SlaveNode::encode_tpdo(PdoChannel& ch, CanFrame& frame) {
  for (std::size_t i = 0; i < ch.mapping.size(); ++i) ch.values[i] = ch.objects[i]->value;
  frame = CanFrame{};
  frame.id = ch.cob_id;
  return co::encode_pdo(ch.mapping,
                        std::span<const std::int64_t>(ch.values.data(), ch.mapping.size()),
                        frame) == co::PdoStatus::kOk;
}

void SlaveNode::send_tpdo(PdoChannel& ch, const CanFrame& frame, std::uint64_t now_ns) {
  if (send(frame)) ++counters_.tpdos_sent;
  ch.last_frame = frame;
  ch.last_sent_ns = now_ns;
  ch.sent_once = true;
}

void SlaveNode::transmit_sync_pdos() {
  if (nmt_state_ != NmtState::kOperational || disconnected_) return;  // the SYNC never came
  for (PdoChannel& ch : tpdos_) {
    if (!ch.valid || ch.transmission_type > 240) continue;
    CanFrame frame;
    if (ch.transmission_type == 0) {
      if (!encode_tpdo(ch, frame)) continue;
      if (!ch.sent_once || frame.data != ch.last_frame.data) send_tpdo(ch, frame, now_ns_);
      continue;
    }
    if (++ch.sync_count < ch.transmission_type) continue;
    ch.sync_count = 0;
    if (encode_tpdo(ch, frame)) send_tpdo(ch, frame, now_ns_);
  }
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
  if (nmt_state_ != NmtState::kOperational) return;
  for (PdoChannel& ch : tpdos_) {
    if (!ch.valid || ch.transmission_type < 254) continue;
    CanFrame frame;
    if (!encode_tpdo(ch, frame)) continue;
    const bool changed = !ch.sent_once || frame.data != ch.last_frame.data;
    const bool inhibit_over = !ch.sent_once || now_ns >= ch.last_sent_ns + ch.inhibit_ns;
    const bool timer_due = ch.event_timer_ns != 0 && now_ns >= ch.last_sent_ns + ch.event_timer_ns;
    if ((changed && inhibit_over) || timer_due) send_tpdo(ch, frame, now_ns);
  }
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
  if (cob & kPdoInvalidBit) return;
  CanFrame f = co::emcy_frame(id_, code, static_cast<std::uint8_t>(error_register_->value), vendor);
  f.id = cob & 0x7FFu;
  if (send(f)) ++counters_.emcys_sent;
  spdlog::warn("node {}: EMCY 0x{:04X} ({})", id_, code, co::emcy_error_code_text(code));
}

void SlaveNode::send_error_reset() {
  error_register_->value = 0;
  if (nmt_state_ != NmtState::kPreOperational && nmt_state_ != NmtState::kOperational) return;
  const auto cob = static_cast<std::uint32_t>(od_.at(0x1014, 0).value);
  if (cob & kPdoInvalidBit) return;
  CanFrame f = co::emcy_frame(id_, 0x0000, 0);
  f.id = cob & 0x7FFu;
  if (send(f)) ++counters_.emcys_sent;
}

}  // namespace antisway::drivers::canopen
