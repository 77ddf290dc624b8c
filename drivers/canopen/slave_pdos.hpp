#pragma once
// The PDO engine of a CANopen slave (CiA 301 7.5.2.35/36): four RPDOs and four TPDOs, their
// communication (0x1400.., 0x1800..) and mapping (0x1600.., 0x1A00..) objects in the node's
// object dictionary, the checks on SDO writes to them, and the channels built from them: RPDO
// decoding into the mapped objects (at the next SYNC or at once), TPDO encoding and timing.
//
// Rules: a PDO is valid when bit 31 of its COB-ID is clear. The mapping can only be changed
// while the PDO is invalid and sub-index 0 of the mapping is 0 (abort 0x06010000 otherwise),
// mapped objects must exist (0x06020000), be mappable in that direction (0x06040041) and be
// mapped with their full length (0x06040043); the sum of a mapping may not exceed 64 bits
// (0x06040042). The COB-ID of a valid PDO cannot be changed (0x06090030). TPDO transmission
// types: 0 (synchronous, when the data changed), 1..240 (every n-th SYNC), 254/255 (on change,
// paced by the inhibit time, and on the event timer). RPDOs of types 0..240 take effect at the
// next SYNC, 254/255 at once. A PDO of the wrong length is not used (the node raises EMCY 0x8210
// too short or 0x8220 too long, once until a good one arrives).
//
// RPDO deadline monitoring (CiA 301: for an RPDO the event timer, sub 5, is a deadline): once an
// RPDO with an event timer > 0 has been received, a gap of more than the event time until the
// next one is an RPDO timeout, reported once (check_rpdo_deadlines) until the next RPDO re-arms
// it. The node sends EMCY 0x8250 (RPDO timeout) and lets the device react.
//
// It sends nothing itself: the transmit calls hand each due frame to the node's `send(frame)`
// (returning whether it went out). The per-SYNC path does not allocate; rebuilding a channel
// (when the master writes a PDO parameter) is not in it.

#include <array>
#include <cstdint>
#include <initializer_list>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/object_dictionary.hpp"
#include "drivers/canopen/pdo.hpp"

namespace antisway::drivers::canopen {

class SlavePdos {
 public:
  static constexpr unsigned kPdoCount = 4;
  static constexpr unsigned kMaxMappedObjects = 8;

  // Adds the PDO objects to `od` (all PDOs invalid, nothing mapped).
  SlavePdos(ObjectDictionary& od, NodeId node);

  // Default configuration of PDO `pdo_number` (1..4): the dictionary's default values. `mapping`
  // holds mapping values 0xIIIISSLL. Throws std::logic_error for a bad number or mapping.
  void define(bool transmit, unsigned pdo_number, std::uint8_t transmission_type,
              std::initializer_list<std::uint32_t> mapping, bool valid);
  void set_default_event_timer_ms(unsigned tpdo_number, std::uint16_t ms);

  static bool is_pdo_object(std::uint16_t index);
  // The check of an SDO write to a PDO object: 0 or the abort code (0 for other objects).
  std::uint32_t validate_write(const OdEntry& entry, std::int64_t value) const;
  // After a write to a PDO object: its channel follows the dictionary.
  void on_written(const OdEntry& entry);
  // All channels from the dictionary (after setup and after reset communication).
  void rebuild_all();
  // NMT state changed: synchronous counting and change detection start over.
  void restart_transmission();

  std::uint32_t tpdo_cob_id(unsigned pdo_number) const;  // 1..4, with the invalid bit
  std::uint32_t rpdo_cob_id(unsigned pdo_number) const;

  struct RpdoOutcome {
    bool received = false;        // the COB-ID of a valid RPDO
    bool length_error = false;    // too short or too long: not used
    std::uint16_t emcy_code = 0;  // 0x8210 / 0x8220 the first time after a good one
    bool committed = false;       // event-driven type: took effect at once
  };
  // A frame in operational: an RPDO's data waits for the SYNC or is committed at once.
  // `now_ns` arms the RPDO's deadline (its event timer), if it has one.
  RpdoOutcome on_frame(const CanFrame& frame, std::uint64_t now_ns = 0);
  // The number (1..4) of an armed RPDO whose deadline passed (it is disarmed), else 0.
  unsigned check_rpdo_deadlines(std::uint64_t now_ns);
  // Stops deadline monitoring until the next RPDO (e.g. after leaving operational).
  void disarm_rpdo_deadlines();
  // At a SYNC: waiting RPDO data takes effect; true if there was any.
  bool commit_pending_rpdos();

  // At a SYNC (after the node's step): the synchronous TPDOs that are due.
  template <typename Send>
  void transmit_sync(std::uint64_t now_ns, Send&& send);
  // Timers: the event-driven TPDOs (changed and past the inhibit time, or the event timer).
  template <typename Send>
  void transmit_events(std::uint64_t now_ns, Send&& send);

 private:
  struct Channel {
    bool transmit = true;
    bool valid = false;
    std::uint32_t cob_id = 0;
    std::uint8_t transmission_type = 255;
    std::uint64_t inhibit_ns = 0;
    std::uint64_t event_timer_ns = 0;
    PdoMapping mapping;
    std::array<OdEntry*, kMaxMappedObjects> objects{};
    std::array<std::int64_t, kMaxMappedObjects> values{};
    unsigned sync_count = 0;
    bool pending = false;  // RPDO data waiting for the SYNC
    bool length_error_reported = false;
    bool sent_once = false;
    std::uint64_t last_sent_ns = 0;
    CanFrame last_frame{};
    bool deadline_armed = false;  // RPDO: received once since the event timer was set
    std::uint64_t last_received_ns = 0;
  };

  void add_objects(std::uint16_t comm_index, std::uint16_t map_index, bool transmit,
                   std::uint32_t default_cob_id);
  void rebuild(Channel& channel, std::uint16_t comm_index, std::uint16_t map_index);
  static void commit(Channel& channel);
  static bool encode(Channel& channel, CanFrame& frame);
  template <typename Send>
  static void send_tpdo(Channel& channel, const CanFrame& frame, std::uint64_t now_ns, Send& send);

  ObjectDictionary& od_;
  NodeId node_;
  std::array<Channel, kPdoCount> tpdos_{};
  std::array<Channel, kPdoCount> rpdos_{};
};

template <typename Send>
void SlavePdos::send_tpdo(Channel& ch, const CanFrame& frame, std::uint64_t now_ns, Send& send) {
  send(frame);
  ch.last_frame = frame;
  ch.last_sent_ns = now_ns;
  ch.sent_once = true;
}

template <typename Send>
void SlavePdos::transmit_sync(std::uint64_t now_ns, Send&& send) {
  for (Channel& ch : tpdos_) {
    if (!ch.valid || ch.transmission_type > 240) continue;
    CanFrame frame;
    if (ch.transmission_type == 0) {
      if (!encode(ch, frame)) continue;
      if (!ch.sent_once || frame.data != ch.last_frame.data) send_tpdo(ch, frame, now_ns, send);
      continue;
    }
    if (++ch.sync_count < ch.transmission_type) continue;
    ch.sync_count = 0;
    if (encode(ch, frame)) send_tpdo(ch, frame, now_ns, send);
  }
}

template <typename Send>
void SlavePdos::transmit_events(std::uint64_t now_ns, Send&& send) {
  for (Channel& ch : tpdos_) {
    if (!ch.valid || ch.transmission_type < 254) continue;
    CanFrame frame;
    if (!encode(ch, frame)) continue;
    const bool changed = !ch.sent_once || frame.data != ch.last_frame.data;
    const bool inhibit_over = !ch.sent_once || now_ns >= ch.last_sent_ns + ch.inhibit_ns;
    const bool timer_due = ch.event_timer_ns != 0 && now_ns >= ch.last_sent_ns + ch.event_timer_ns;
    if ((changed && inhibit_over) || timer_due) send_tpdo(ch, frame, now_ns, send);
  }
}

}  // namespace antisway::drivers::canopen
