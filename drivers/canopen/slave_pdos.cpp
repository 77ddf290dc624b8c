#include "drivers/canopen/slave_pdos.hpp"

#include <span>
#include <stdexcept>

#include "drivers/canopen/restricted_can_id.hpp"
#include "drivers/canopen/sdo_abort.hpp"

namespace antisway::drivers::canopen {

namespace abort = sdo_abort;

namespace {

constexpr std::uint32_t kPdoInvalidBit = 0x80000000u;
constexpr std::uint32_t kPdoNoRtrBit = 0x40000000u;
constexpr std::uint32_t kExtendedFrameBit = 0x20000000u;
constexpr std::uint16_t kRpdoCommBase = 0x1400, kRpdoMapBase = 0x1600;
constexpr std::uint16_t kTpdoCommBase = 0x1800, kTpdoMapBase = 0x1A00;

bool is_pdo_comm(std::uint16_t index) {
  return (index >= kRpdoCommBase && index < kRpdoCommBase + SlavePdos::kPdoCount) ||
         (index >= kTpdoCommBase && index < kTpdoCommBase + SlavePdos::kPdoCount);
}
bool is_pdo_map(std::uint16_t index) {
  return (index >= kRpdoMapBase && index < kRpdoMapBase + SlavePdos::kPdoCount) ||
         (index >= kTpdoMapBase && index < kTpdoMapBase + SlavePdos::kPdoCount);
}
bool is_tpdo_index(std::uint16_t index) { return index >= kTpdoCommBase; }
std::uint16_t comm_index_of(std::uint16_t index) {
  return is_pdo_map(index) ? static_cast<std::uint16_t>(index - 0x200) : index;
}
std::uint16_t map_index_of(std::uint16_t index) {
  return is_pdo_comm(index) ? static_cast<std::uint16_t>(index + 0x200) : index;
}

}  // namespace

SlavePdos::SlavePdos(ObjectDictionary& od, NodeId node) : od_(od), node_(node) {
  for (unsigned n = 0; n < kPdoCount; ++n) {
    add_objects(static_cast<std::uint16_t>(kRpdoCommBase + n),
                static_cast<std::uint16_t>(kRpdoMapBase + n), false,
                kPdoInvalidBit | canopen::rpdo_cob_id(n + 1, node_));
    add_objects(static_cast<std::uint16_t>(kTpdoCommBase + n),
                static_cast<std::uint16_t>(kTpdoMapBase + n), true,
                kPdoInvalidBit | canopen::tpdo_cob_id(n + 1, node_));
  }
}

void SlavePdos::add_objects(std::uint16_t comm_index, std::uint16_t map_index, bool transmit,
                            std::uint32_t default_cob_id) {
  using T = OdType;
  using A = OdAccess;
  // TPDO: sub 1 COB-ID, 2 transmission type, 3 inhibit time (100 us), 5 event timer (ms); sub 4
  // is reserved in CiA 301 and absent here. RPDO: sub 1, 2 and 5 (the event timer as the
  // deadline, ms).
  od_.add(comm_index, 0, T::kUnsigned8, A::kConst, 5, "highest sub-index");
  od_.add(comm_index, 1, T::kUnsigned32, A::kRw, default_cob_id, "COB-ID");
  od_.add(comm_index, 2, T::kUnsigned8, A::kRw, 1, "transmission type");
  if (transmit) od_.add(comm_index, 3, T::kUnsigned16, A::kRw, 0, "inhibit time (100 us)");
  od_.add(comm_index, 5, T::kUnsigned16, A::kRw, 0,
          transmit ? "event timer (ms)" : "event timer (ms, the RPDO deadline)");
  od_.add(map_index, 0, T::kUnsigned8, A::kRw, 0, "number of mapped objects").max =
      kMaxMappedObjects;
  for (std::uint8_t s = 1; s <= kMaxMappedObjects; ++s) {
    od_.add(map_index, s, T::kUnsigned32, A::kRw, 0, "mapped object");
  }
}

void SlavePdos::define(bool transmit, unsigned pdo_number, std::uint8_t transmission_type,
                       std::initializer_list<std::uint32_t> mapping, bool valid) {
  if (pdo_number < 1 || pdo_number > kPdoCount || mapping.size() > kMaxMappedObjects) {
    throw std::logic_error("define PDO: bad PDO number or mapping");
  }
  const auto comm =
      static_cast<std::uint16_t>((transmit ? kTpdoCommBase : kRpdoCommBase) + pdo_number - 1);
  const auto map = static_cast<std::uint16_t>(comm + 0x200);
  const std::uint32_t cob =
      transmit ? canopen::tpdo_cob_id(pdo_number, node_) : canopen::rpdo_cob_id(pdo_number, node_);
  auto set_default = [](OdEntry& e, std::int64_t v) { e.value = e.default_value = v; };
  set_default(od_.at(comm, 1), valid ? cob : (cob | kPdoInvalidBit));
  set_default(od_.at(comm, 2), transmission_type);
  std::uint8_t sub = 1;
  for (std::uint32_t m : mapping) set_default(od_.at(map, sub++), m);
  set_default(od_.at(map, 0), static_cast<std::int64_t>(mapping.size()));
}

void SlavePdos::set_default_event_timer_ms(unsigned tpdo_number, std::uint16_t ms) {
  OdEntry& timer = od_.at(static_cast<std::uint16_t>(kTpdoCommBase + tpdo_number - 1), 5);
  timer.value = timer.default_value = ms;
}

bool SlavePdos::is_pdo_object(std::uint16_t index) {
  return is_pdo_comm(index) || is_pdo_map(index);
}

void SlavePdos::rebuild_all() {
  for (unsigned n = 0; n < kPdoCount; ++n) {
    rpdos_[n].transmit = false;
    tpdos_[n].transmit = true;
    rebuild(rpdos_[n], static_cast<std::uint16_t>(kRpdoCommBase + n),
            static_cast<std::uint16_t>(kRpdoMapBase + n));
    rebuild(tpdos_[n], static_cast<std::uint16_t>(kTpdoCommBase + n),
            static_cast<std::uint16_t>(kTpdoMapBase + n));
  }
}

void SlavePdos::rebuild(Channel& ch, std::uint16_t comm_index, std::uint16_t map_index) {
  const auto cob = static_cast<std::uint32_t>(od_.at(comm_index, 1).value);
  ch.cob_id = cob & 0x7FFu;
  ch.transmission_type = static_cast<std::uint8_t>(od_.at(comm_index, 2).value);
  if (ch.transmit) {
    ch.inhibit_ns = static_cast<std::uint64_t>(od_.at(comm_index, 3).value) * 100'000u;
  }
  ch.event_timer_ns = static_cast<std::uint64_t>(od_.at(comm_index, 5).value) * 1'000'000u;
  ch.deadline_armed = false;
  ch.mapping = PdoMapping{};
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
    ch.mapping.add(PdoEntry::from_mapping_value(value, od_type_is_signed(object->type)));
    ch.objects[s - 1u] = object;
  }
  ch.valid = ok && (cob & kPdoInvalidBit) == 0;
  ch.sync_count = 0;
  ch.pending = false;
  ch.sent_once = false;
  ch.length_error_reported = false;
}

void SlavePdos::restart_transmission() {
  for (Channel& ch : tpdos_) {
    ch.sync_count = 0;
    ch.sent_once = false;
  }
}

std::uint32_t SlavePdos::tpdo_cob_id(unsigned pdo_number) const {
  const OdEntry* e = od_.find(static_cast<std::uint16_t>(kTpdoCommBase + pdo_number - 1), 1);
  return e ? static_cast<std::uint32_t>(e->value) : 0;
}

std::uint32_t SlavePdos::rpdo_cob_id(unsigned pdo_number) const {
  const OdEntry* e = od_.find(static_cast<std::uint16_t>(kRpdoCommBase + pdo_number - 1), 1);
  return e ? static_cast<std::uint32_t>(e->value) : 0;
}

std::uint32_t SlavePdos::validate_write(const OdEntry& e, std::int64_t value) const {
  if (!is_pdo_object(e.index)) return 0;
  const bool transmit = is_tpdo_index(e.index);
  const std::uint16_t comm = comm_index_of(e.index);
  const std::uint16_t map = map_index_of(e.index);
  const auto cob = static_cast<std::uint32_t>(od_.at(comm, 1).value);
  const bool valid_now = (cob & kPdoInvalidBit) == 0;
  if (is_pdo_comm(e.index)) {
    if (e.subindex == 1) {
      const auto v = static_cast<std::uint32_t>(value);
      if (v & kExtendedFrameBit) return abort::kInvalidValue;  // 11-bit identifiers only
      // A valid PDO on NMT's, SYNC's, an SDO's or error control's CAN-ID would collide with them.
      if (!(v & kPdoInvalidBit) && is_restricted_can_id(v & 0x7FFu)) return abort::kInvalidValue;
      // CiA 301: the COB-ID of a valid PDO cannot change; set bit 31 first.
      if (valid_now && !(v & kPdoInvalidBit) && (v & 0x7FFu) != (cob & 0x7FFu)) {
        return abort::kInvalidValue;
      }
      (void)kPdoNoRtrBit;  // accepted either way: the nodes never answer RTRs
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

void SlavePdos::on_written(const OdEntry& e) {
  if (!is_pdo_object(e.index)) return;
  const std::uint16_t comm = comm_index_of(e.index);
  const unsigned n = comm & 0x3u;
  Channel& ch = is_tpdo_index(e.index) ? tpdos_[n] : rpdos_[n];
  rebuild(ch, comm, map_index_of(e.index));
}

SlavePdos::RpdoOutcome SlavePdos::on_frame(const CanFrame& frame, std::uint64_t now_ns) {
  RpdoOutcome out;
  for (Channel& ch : rpdos_) {
    if (!ch.valid || frame.id != ch.cob_id) continue;
    out.received = true;
    std::span<std::int64_t> values(ch.values.data(), ch.mapping.size());
    const PdoStatus status = decode_pdo(ch.mapping, frame, values);
    if (status == PdoStatus::kFrameTooShort || status == PdoStatus::kFrameTooLong) {
      out.length_error = true;
      if (!ch.length_error_reported) {
        ch.length_error_reported = true;
        out.emcy_code = status == PdoStatus::kFrameTooShort ? 0x8210 : 0x8220;
      }
      return out;
    }
    if (status != PdoStatus::kOk) return out;
    ch.length_error_reported = false;
    if (ch.event_timer_ns != 0) {
      ch.deadline_armed = true;
      ch.last_received_ns = now_ns;
    }
    if (ch.transmission_type <= 240) {
      ch.pending = true;  // takes effect at the next SYNC
    } else {
      commit(ch);
      out.committed = true;
    }
    return out;
  }
  return out;
}

unsigned SlavePdos::check_rpdo_deadlines(std::uint64_t now_ns) {
  for (unsigned n = 0; n < kPdoCount; ++n) {
    Channel& ch = rpdos_[n];
    if (!ch.valid || !ch.deadline_armed || now_ns <= ch.last_received_ns + ch.event_timer_ns) {
      continue;
    }
    ch.deadline_armed = false;
    return n + 1;
  }
  return 0;
}

void SlavePdos::disarm_rpdo_deadlines() {
  for (Channel& ch : rpdos_) ch.deadline_armed = false;
}

void SlavePdos::commit(Channel& ch) {
  for (std::size_t i = 0; i < ch.mapping.size(); ++i) ch.objects[i]->value = ch.values[i];
  ch.pending = false;
}

bool SlavePdos::commit_pending_rpdos() {
  bool any = false;
  for (Channel& ch : rpdos_) {
    if (ch.pending) {
      commit(ch);
      any = true;
    }
  }
  return any;
}

bool SlavePdos::encode(Channel& ch, CanFrame& frame) {
  for (std::size_t i = 0; i < ch.mapping.size(); ++i) ch.values[i] = ch.objects[i]->value;
  frame = CanFrame{};
  frame.id = ch.cob_id;
  return encode_pdo(ch.mapping, std::span<const std::int64_t>(ch.values.data(), ch.mapping.size()),
                    frame) == PdoStatus::kOk;
}

}  // namespace antisway::drivers::canopen
