#pragma once
// One CANopen slave node (CiA 301), the slave side of the stack that crane-sim's simulated
// devices (tools/crane_sim) are built on: the communication objects of its object
// dictionary, the SDO server, the NMT state machine with boot-up, the heartbeat producer
// (0x1017), a heartbeat consumer (0x1016, for the master's heartbeat), EMCY (0x1014, 0x1001,
// 0x1003), and four RPDOs and four TPDOs configured by 0x1400../0x1600.. and 0x1800../0x1A00..
// that follow whatever mapping the master writes by SDO.
//
// Device profiles (crane-sim's drive, inclinometer, I/O module) derive from it, add their objects
// and default PDOs in their constructor and then call finish_setup(). Its fault injection
// (silent, disconnected) is for simulated devices: a real node has no use for it.
//
// Time is an argument (ns, any monotonic origin). Frames go out through the CanBus the node was
// given; a refused send is counted and dropped (a real node's full transmit queue). The per-SYNC
// path (RPDO commit, TPDO encode and send) does not allocate.
//
// The PDOs and their rules are the PDO engine's (slave_pdos.hpp); the node adds the EMCY for a
// PDO of the wrong length and the NMT state they need (operational).
//
// Master heartbeat loss (0x1016): EMCY 0x8130, error register bit 4, then the error behaviour of
// 0x1029 sub 1 (0: to pre-operational if operational, the CiA 301 default; 1: no change;
// 2: stopped), then on_heartbeat_lost() for the device's own reaction.
//
// RPDO deadline (the RPDO's event timer, 0x1400.. sub 5, in operational): EMCY 0x8250 (RPDO
// timeout, error register bit 4), then on_rpdo_timeout() for the device's own reaction.

#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>

#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/canopen/nmt.hpp"
#include "drivers/canopen/object_dictionary.hpp"
#include "drivers/canopen/pdo.hpp"
#include "drivers/canopen/sdo_server.hpp"
#include "drivers/canopen/slave_pdos.hpp"

namespace antisway::drivers::canopen {

struct NodeIdentity {
  std::uint32_t device_type = 0;  // 0x1000
  std::uint32_t vendor_id = 0;    // 0x1018 sub 1..4
  std::uint32_t product_code = 0;
  std::uint32_t revision = 0;
  std::uint32_t serial = 0;
  std::string device_name;  // 0x1008
  std::string hardware_version = "sim";
  std::string software_version = "crane-sim 0.1";
};

struct NodeCommSettings {
  std::uint16_t heartbeat_producer_ms = 100;  // 0x1017 default
  NodeId master_node = 0;                     // 0x1016 sub 1 default (0: consumer off)
  std::uint16_t master_heartbeat_timeout_ms = 0;
  std::uint32_t cycle_period_us = 1000;  // 0x1006
  // Defaults of the TPDOs the devices define (0x1800.. sub 2 and sub 5): 1 = every SYNC; 255
  // with an event timer makes them flow without a SYNC producer.
  std::uint8_t tpdo_transmission_type = 1;
  std::uint16_t tpdo_event_timer_ms = 0;
};

// Error register bits (0x1001).
namespace error_register {
inline constexpr std::uint8_t kGeneric = 0x01;
inline constexpr std::uint8_t kCurrent = 0x02;
inline constexpr std::uint8_t kVoltage = 0x04;
inline constexpr std::uint8_t kTemperature = 0x08;
inline constexpr std::uint8_t kCommunication = 0x10;
inline constexpr std::uint8_t kDeviceProfile = 0x20;
inline constexpr std::uint8_t kManufacturer = 0x80;
}  // namespace error_register

struct NodeCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t sends_refused = 0;       // the bus refused (queue full, bus off)
  std::uint64_t silent_drops = 0;        // frames not sent because the node was silent/disconnected
  std::uint64_t disconnected_drops = 0;  // frames (SYNCs included) that never reached the node
  std::uint64_t tpdos_sent = 0;
  std::uint64_t rpdos_received = 0;
  std::uint64_t rpdo_length_errors = 0;
  std::uint64_t emcys_sent = 0;
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t master_heartbeat_timeouts = 0;
  std::uint64_t rpdo_timeouts = 0;
  std::uint64_t syncs = 0;
};

class SlaveNode {
 public:
  SlaveNode(CanBus& bus, NodeId node, const NodeIdentity& identity, const NodeCommSettings& comm);
  virtual ~SlaveNode() = default;
  SlaveNode(const SlaveNode&) = delete;
  SlaveNode& operator=(const SlaveNode&) = delete;

  // Power-on: sends the boot-up message and enters pre-operational.
  void power_on(std::uint64_t now_ns);
  // A frame from the bus (NMT, this node's SDO requests and RPDOs, the master's heartbeat);
  // other frames are ignored. SYNC is not handled here: see on_sync / transmit_sync_pdos.
  void on_frame(const CanFrame& frame, std::uint64_t now_ns);
  // At a SYNC, before the physics step: synchronous RPDO data takes effect.
  void on_sync();
  // At a SYNC, after the physics step: synchronous TPDOs go out (operational only).
  void transmit_sync_pdos();
  // Timers: heartbeat producer, master heartbeat consumer, event-driven TPDOs.
  void poll(std::uint64_t now_ns);

  // EMCY with `code` (CiA 301 / device profile); sets the generic bit and `register_bits` in
  // 0x1001 and records the code in 0x1003. Sent only if pre-operational or operational.
  void send_emcy(std::uint16_t code, std::uint8_t register_bits,
                 const std::array<std::uint8_t, 5>& vendor = {});
  // EMCY 0x0000 (error reset) and error register 0.
  void send_error_reset();

  // Fault injection: a silent node sends nothing (no heartbeat, PDO, SDO response or EMCY) but
  // keeps receiving, as a node whose transmitter died.
  void set_silent(bool silent) { silent_ = silent; }
  bool silent() const { return silent_; }
  // Fault injection: a disconnected node (a cut cable) neither sends nor receives anything (no
  // NMT, SDO, PDO, SYNC or heartbeat reaches it). Its own timers run on, so its master-heartbeat
  // consumer (0x1016) times out and the device reacts by itself (on_heartbeat_lost).
  void set_disconnected(bool disconnected) { disconnected_ = disconnected; }
  bool disconnected() const { return disconnected_; }

  NodeId id() const { return id_; }
  NmtState nmt_state() const { return nmt_state_; }
  ObjectDictionary& od() { return od_; }
  const ObjectDictionary& od() const { return od_; }
  const NodeCounters& counters() const { return counters_; }
  const SdoServerCounters& sdo_counters() const { return sdo_.counters(); }
  std::uint32_t tpdo_cob_id(unsigned pdo_number) const;  // 1..4, with the invalid bit
  std::uint32_t rpdo_cob_id(unsigned pdo_number) const;

 protected:
  // Default PDO configuration (the dictionary's default values). `mapping` holds mapping values
  // 0xIIIISSLL. Only before finish_setup(). TPDOs get the transmission type and event timer of
  // NodeCommSettings.
  void define_tpdo(unsigned pdo_number, std::initializer_list<std::uint32_t> mapping,
                   bool valid = true);
  void define_rpdo(unsigned pdo_number, std::uint8_t transmission_type,
                   std::initializer_list<std::uint32_t> mapping, bool valid = true);
  // Builds the PDO channels from the dictionary; call at the end of the derived constructor.
  void finish_setup();

  bool send(const CanFrame& frame);

  // Device hooks.
  virtual void on_rpdo_committed() {}
  virtual void on_heartbeat_lost(std::uint64_t now_ns);
  virtual void on_rpdo_timeout(unsigned /*rpdo_number*/, std::uint64_t /*now_ns*/) {}
  virtual void on_reset_application() {}
  virtual void on_object_written(const OdEntry& /*entry*/) {}
  virtual std::uint32_t validate_write(const OdEntry& /*entry*/, std::int64_t /*value*/) {
    return 0;
  }

 private:
  void add_communication_objects(const NodeIdentity& identity, const NodeCommSettings& comm);
  void configure_heartbeats(std::uint64_t now_ns);
  std::uint32_t validate(const OdEntry& entry, std::int64_t value);
  void observe(const OdEntry& entry);
  void handle_nmt(const CanFrame& frame, std::uint64_t now_ns);
  void reset_communication(std::uint64_t now_ns);
  void send_tpdo(const CanFrame& frame);
  void require_setup_not_finished() const;
  void record_error(std::uint16_t code);

  CanBus& bus_;
  NodeId id_;
  NodeCommSettings comm_;
  ObjectDictionary od_;
  SdoServer sdo_;
  SlavePdos pdos_;
  NmtState nmt_state_ = NmtState::kBootUp;
  bool silent_ = false;
  bool disconnected_ = false;
  bool setup_finished_ = false;
  HeartbeatConsumer master_heartbeat_;
  NodeId watched_master_ = 0;
  std::uint64_t heartbeat_period_ns_ = 0;
  std::uint64_t next_heartbeat_ns_ = 0;
  std::uint64_t now_ns_ = 0;  // the latest time seen, for sends outside poll()
  NodeCounters counters_;
  OdEntry* error_register_ = nullptr;
};

}  // namespace antisway::drivers::canopen
