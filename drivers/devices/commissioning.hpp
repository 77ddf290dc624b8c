#pragma once
// SDO commissioning of one CANopen node at start-up, from a plain struct (the YAML loader fills
// it): NMT enter pre-operational, identity check (0x1018), values to read back (e.g. the
// inclinometer's resolution 0x6000, the drive's rated torque 0x6076), PDO communication and
// mapping parameters, device-specific writes, heartbeat producer (0x1017) and consumer (0x1016)
// times, mode of operation (0x6060, checked in 0x6061), then NMT start.
//
// PDOs are remapped as CiA 301 requires: COB-ID with bit 31 set (PDO invalid), transmission
// type, mapping sub 0 = 0, the entries, sub 0 = count, then the COB-ID with bit 31 clear.
//
// Every other PDO the device has is made invalid (invalidate_unused_pdos): a device's default
// PDOs that the plan does not use would otherwise stay valid, loading the bus with TPDOs nobody
// counts and leaving RPDO COB-IDs that write its objects (e.g. a second controlword). For each
// direction PDO 1, 2, ... up to 512 not in the plan, the COB-ID (sub 1 of 0x1400.. / 0x1800..)
// is read and, if bit 31 is clear, written back with bit 31 set (the identifier unchanged: CiA
// 301 forbids changing it while the PDO is valid). The first PDO whose communication object
// does not exist (abort 0x06020000 or 0x06090011) ends the scan of that direction; the report's
// notes say where. Any other failure stops commissioning: an RPDO that cannot be made invalid
// may still write the controlword.
//
// An optional write (SdoValueWrite::optional) that the device aborts as absent (0x06020000
// object, 0x06090011 sub-index does not exist) is a warning in the report, not a failure. A
// write with read_back is read again and must hold the value written.
//
// Blocking (commissioning is not real-time). The first failure stops the node's commissioning;
// its message names the node, what was being done, the object as index:sub in hex, and the SDO
// outcome with the CiA 301 abort text.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/pdo.hpp"
#include "drivers/canopen/sdo_blocking.hpp"
#include "drivers/canopen/sdo_client.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia402_state.hpp"

namespace antisway::drivers {

struct IdentityCheck {
  std::uint32_t vendor_id = 0;            // 0x1018 sub 1
  std::uint32_t product_code = 0;         // 0x1018 sub 2
  std::optional<std::uint32_t> revision;  // 0x1018 sub 3, checked only if given
};

// Direction as the device's object dictionary names it: an RPDO is received by the device
// (0x1400 / 0x1600), a TPDO transmitted by it (0x1800 / 0x1A00).
enum class PdoDirection : std::uint8_t { kRpdo, kTpdo };

struct PdoCommissioning {
  PdoDirection direction = PdoDirection::kTpdo;
  unsigned number = 1;       // 1..512
  std::uint32_t cob_id = 0;  // 11-bit id (bit 30 may be given); 0 = predefined (PDO 1..4 only)
  bool enabled = true;       // false: only written invalid (bit 31), e.g. unused default PDOs
  std::uint8_t transmission_type = 1;  // 1 = synchronous, every SYNC
  std::vector<canopen::PdoEntry> entries;
};

struct HeartbeatConsumerTime {
  canopen::NodeId producer = 0;  // e.g. the master, so the device stops if the master dies
  std::uint16_t time_ms = 0;
};

struct SdoValueWrite {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;
  std::uint8_t size = 4;   // 1, 2 or 4 bytes
  std::string what;        // for the error message, e.g. "quick stop option code"
  bool optional = false;   // absent on the device (object or sub-index): a warning, not a failure
  bool read_back = false;  // read again after the write; a different value fails commissioning
};

struct SdoValueRead {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 4;  // 1, 2 or 4 bytes (unsigned; reinterpret for signed objects)
  std::string what;
};

struct NodeCommissioning {
  std::string name;  // "drive", "inclinometer", ... for messages
  canopen::NodeId node = 0;
  bool enter_pre_operational = true;  // NMT 0x80 first: PDOs may be remapped only there
  std::optional<IdentityCheck> identity;
  std::vector<SdoValueRead> reads;
  std::vector<PdoCommissioning> pdos;
  bool invalidate_unused_pdos = true;  // every PDO the device has and `pdos` does not name
  std::vector<SdoValueWrite> writes;
  std::optional<std::uint16_t> heartbeat_producer_ms;      // 0x1017
  std::vector<HeartbeatConsumerTime> heartbeat_consumers;  // 0x1016 sub 1, 2, ...
  std::optional<std::int8_t> mode_of_operation;            // 0x6060 / 0x6061 (CiA 402)
  cia402::ModeChangeOptions mode_change;                   // halt cleared in 0x6040 first
  unsigned mode_display_attempts = 10;  // reads of 0x6061 until it shows the mode
  bool start = true;                    // NMT start at the end
};

struct CommissioningOptions {
  std::chrono::nanoseconds sdo_response_timeout = std::chrono::milliseconds(200);
  canopen::BlockingSdoOptions sdo;  // idle hook, other frames, total timeout per transfer
};

struct ObjectValue {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;
};

struct CommissioningReport {
  bool ok = false;
  std::string error;  // empty when ok
  canopen::NodeId node = 0;
  std::optional<canopen::SdoResult> sdo_failure;  // the failed transfer, if an SDO failed
  std::optional<std::uint32_t> vendor_id, product_code, revision;
  std::vector<ObjectValue> values_read;  // the `reads`, in order
  std::optional<std::int8_t> mode_displayed;
  unsigned sdo_transfers = 0;
  // The COB-IDs (sub 1 of the communication objects) of the PDOs not in the plan, as they are
  // now: bit 31 set, whether commissioning set it or the device had.
  std::vector<ObjectValue> unused_pdos_invalid;
  std::vector<ObjectValue> absent_writes;  // optional writes the device aborted as absent
  std::vector<std::string> notes;          // e.g. where the unused-PDO scan ended
  std::vector<std::string> warnings;       // e.g. an optional object the device lacks

  std::optional<std::uint32_t> value(std::uint16_t index, std::uint8_t subindex) const;
};

// CiA 301's layout of a PDO: its communication object (0x1400 / 0x1800 + n - 1), its mapping
// object (0x1600 / 0x1A00 + n - 1), and the COB-ID commissioning gives it (the plan's, else the
// predefined one for the node), without the valid bit; bit 31 set = PDO not valid.
inline constexpr std::uint32_t kPdoInvalidBit = 0x80000000u;
std::string pdo_name(const PdoCommissioning& pdo);  // "TPDO2"
std::uint16_t communication_index(const PdoCommissioning& pdo);
std::uint16_t mapping_index(const PdoCommissioning& pdo);
std::uint32_t pdo_cob_id(const PdoCommissioning& pdo, canopen::NodeId node);
std::uint16_t communication_index(PdoDirection direction, unsigned number);
// The abort codes that say the object or sub-index is not in the device's dictionary.
bool is_absent_object_abort(std::uint32_t abort_code);

// Problems with the plan itself (node id, PDO numbers, mapping size, sizes), all at once;
// empty if it can be run.
std::vector<std::string> check_plan(const NodeCommissioning& plan);

// Runs the plan. Throws std::invalid_argument with check_plan's problems if there are any;
// every failure on the bus is in the report instead.
CommissioningReport commission_node(CanBus& bus, const NodeCommissioning& plan,
                                    const CommissioningOptions& options = {});

// The PDOs of the devices this project drives, from their driver configurations (one source
// for the mapping the driver decodes and the mapping commissioning writes).
std::vector<PdoCommissioning> cia402_pdos(const Cia402DriveConfig& drive);
// cob_id 0 = predefined for the plan's node.
std::vector<PdoCommissioning> cia410_pdos(std::uint32_t tpdo1_cob_id = 0);  // 0x6010 i16
std::vector<PdoCommissioning> cia401_pdos(std::uint32_t tpdo1_cob_id = 0);  // 0x6000:01 u8

}  // namespace antisway::drivers
