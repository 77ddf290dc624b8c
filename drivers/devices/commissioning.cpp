#include "drivers/devices/commissioning.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "drivers/canopen/nmt.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"

namespace antisway::drivers {

namespace co = canopen;

namespace {

std::string hex(std::uint32_t value, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%0*X", digits, static_cast<unsigned>(value));
  return buf;
}

std::string object_name(std::uint16_t index, std::uint8_t subindex) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%04X:%02X", static_cast<unsigned>(index),
                static_cast<unsigned>(subindex));
  return buf;
}

}  // namespace

std::string pdo_name(const PdoCommissioning& pdo) {
  return (pdo.direction == PdoDirection::kTpdo ? "TPDO" : "RPDO") + std::to_string(pdo.number);
}
std::uint16_t communication_index(PdoDirection direction, unsigned number) {
  return static_cast<std::uint16_t>((direction == PdoDirection::kTpdo ? 0x1800 : 0x1400) + number -
                                    1);
}
std::uint16_t communication_index(const PdoCommissioning& pdo) {
  return communication_index(pdo.direction, pdo.number);
}
bool is_absent_object_abort(std::uint32_t abort_code) {
  return abort_code == 0x06020000u || abort_code == 0x06090011u;
}
std::uint16_t mapping_index(const PdoCommissioning& pdo) {
  return static_cast<std::uint16_t>((pdo.direction == PdoDirection::kTpdo ? 0x1A00 : 0x1600) +
                                    pdo.number - 1);
}
std::uint32_t pdo_cob_id(const PdoCommissioning& pdo, co::NodeId node) {
  if (pdo.cob_id != 0) return pdo.cob_id & ~kPdoInvalidBit;
  return pdo.direction == PdoDirection::kTpdo ? co::tpdo_cob_id(pdo.number, node)
                                              : co::rpdo_cob_id(pdo.number, node);
}

namespace {

// One node's run: an SDO client and the report, with the message formats in one place.
class Run {
 public:
  Run(CanBus& bus, const NodeCommissioning& plan, const CommissioningOptions& options)
      : bus_(bus),
        plan_(plan),
        options_(options),
        client_(bus, plan.node, static_cast<std::uint64_t>(options.sdo_response_timeout.count())) {
    report_.node = plan.node;
  }

  CommissioningReport run() {
    if (plan_.enter_pre_operational &&
        !nmt(co::NmtCommand::kEnterPreOperational, "entering pre-operational")) {
      return report_;
    }
    if (plan_.identity && !check_identity(*plan_.identity)) return report_;
    for (const SdoValueRead& r : plan_.reads) {
      std::uint32_t v = 0;
      if (!read(r.index, r.subindex, r.size, "reading " + r.what, v)) return report_;
      report_.values_read.push_back({r.index, r.subindex, v});
    }
    for (const PdoCommissioning& pdo : plan_.pdos) {
      if (!configure_pdo(pdo)) return report_;
    }
    if (plan_.invalidate_unused_pdos) {
      if (!invalidate_unused(PdoDirection::kRpdo)) return report_;
      if (!invalidate_unused(PdoDirection::kTpdo)) return report_;
    }
    for (const SdoValueWrite& w : plan_.writes) {
      if (!value_write(w)) return report_;
    }
    if (plan_.heartbeat_producer_ms &&
        !write(0x1017, 0, *plan_.heartbeat_producer_ms, 2, "writing the heartbeat producer time")) {
      return report_;
    }
    for (std::size_t i = 0; i < plan_.heartbeat_consumers.size(); ++i) {
      const HeartbeatConsumerTime& c = plan_.heartbeat_consumers[i];
      const std::uint32_t value = (std::uint32_t{c.producer} << 16) | c.time_ms;
      if (!write(0x1016, static_cast<std::uint8_t>(i + 1), value, 4,
                 "writing the heartbeat consumer time for node " + std::to_string(c.producer))) {
        return report_;
      }
    }
    if (plan_.mode_of_operation && !set_mode(*plan_.mode_of_operation)) return report_;
    if (plan_.start && !nmt(co::NmtCommand::kStart, "starting (NMT start)")) return report_;
    report_.ok = true;
    return report_;
  }

 private:
  std::string head(const std::string& doing, std::uint16_t index, std::uint8_t subindex) const {
    std::string s = "node " + std::to_string(plan_.node);
    if (!plan_.name.empty()) s += " (" + plan_.name + ")";
    return s + ": " + doing + " (object " + object_name(index, subindex) + "): ";
  }

  std::string describe_sdo(const std::string& doing, const co::SdoResult& r) const {
    std::string s = head(doing, r.index, r.subindex) + co::to_string(r.outcome);
    if (r.reason[0] != '\0') s += std::string(" (") + r.reason + ")";
    if (r.abort_code != 0)
      s += ": " + hex(r.abort_code, 8) + " " + co::sdo_abort_text(r.abort_code);
    return s;
  }

  bool fail_sdo(const std::string& doing, const co::SdoResult& r) {
    report_.error = describe_sdo(doing, r);
    report_.sdo_failure = r;
    return false;
  }

  static bool absent(const co::SdoResult& r) {
    return r.outcome == co::SdoOutcome::kServerAbort && is_absent_object_abort(r.abort_code);
  }

  bool fail(const std::string& doing, std::uint16_t index, std::uint8_t subindex,
            const std::string& what) {
    report_.error = head(doing, index, subindex) + what;
    return false;
  }

  bool nmt(co::NmtCommand command, const char* doing) {
    const SendResult r = bus_.send(co::nmt_command_frame(command, plan_.node));
    if (r == SendResult::kSent) return true;
    std::string s = "node " + std::to_string(plan_.node);
    if (!plan_.name.empty()) s += " (" + plan_.name + ")";
    report_.error = s + ": " + doing + ": the bus refused the NMT frame";
    return false;
  }

  bool write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
             const std::string& doing) {
    const co::SdoResult r = download(index, sub, value, size);
    return r.ok() || fail_sdo(doing + " = " + hex(value, 2 * size), r);
  }

  co::SdoResult download(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                         std::uint8_t size) {
    ++report_.sdo_transfers;
    co::SdoResult r;
    switch (size) {
      case 1:
        r = co::sdo_download_value(client_, index, sub, static_cast<std::uint8_t>(value),
                                   options_.sdo);
        break;
      case 2:
        r = co::sdo_download_value(client_, index, sub, static_cast<std::uint16_t>(value),
                                   options_.sdo);
        break;
      default:
        r = co::sdo_download_value(client_, index, sub, value, options_.sdo);
        break;
    }
    return r;
  }

  bool read(std::uint16_t index, std::uint8_t sub, std::uint8_t size, const std::string& doing,
            std::uint32_t& value) {
    const co::SdoResult r = upload(index, sub, size, value);
    return r.ok() || fail_sdo(doing, r);
  }

  co::SdoResult upload(std::uint16_t index, std::uint8_t sub, std::uint8_t size,
                       std::uint32_t& value) {
    ++report_.sdo_transfers;
    co::SdoResult r;
    if (size == 1) {
      std::uint8_t v = 0;
      r = co::sdo_upload_value(client_, index, sub, v, options_.sdo);
      value = v;
    } else if (size == 2) {
      std::uint16_t v = 0;
      r = co::sdo_upload_value(client_, index, sub, v, options_.sdo);
      value = v;
    } else {
      r = co::sdo_upload_value(client_, index, sub, value, options_.sdo);
    }
    return r;
  }

  // PDO 1, 2, ... of `direction` that the plan does not name, until one does not exist.
  bool invalidate_unused(PdoDirection direction) {
    const char* kind = direction == PdoDirection::kTpdo ? "TPDO" : "RPDO";
    for (unsigned n = 1; n <= 512; ++n) {
      const bool planned = std::any_of(
          plan_.pdos.begin(), plan_.pdos.end(),
          [&](const PdoCommissioning& p) { return p.direction == direction && p.number == n; });
      if (planned) continue;
      const std::uint16_t comm = communication_index(direction, n);
      const std::string name = kind + std::to_string(n);
      std::uint32_t cob = 0;
      const co::SdoResult r = upload(comm, 1, 4, cob);
      if (absent(r)) {
        report_.notes.push_back(head("scanning for unused PDOs", comm, 1) + "the device has no " +
                                name + " (" + hex(r.abort_code, 8) + " " +
                                co::sdo_abort_text(r.abort_code) + "): the " + kind +
                                " scan ends here");
        return true;
      }
      if (!r.ok()) return fail_sdo("reading the unused " + name + " COB-ID", r);
      if ((cob & kPdoInvalidBit) == 0) {
        cob |= kPdoInvalidBit;
        if (!write(comm, 1, cob, 4, "invalidating the unused " + name + " (COB-ID bit 31)")) {
          return false;
        }
      }
      report_.unused_pdos_invalid.push_back({comm, 1, cob});
    }
    return true;
  }

  bool value_write(const SdoValueWrite& w) {
    const std::string doing = "writing " + w.what + " = " + hex(w.value, 2 * w.size);
    const co::SdoResult r = download(w.index, w.subindex, w.value, w.size);
    if (w.optional && absent(r)) {
      report_.warnings.push_back(describe_sdo(doing, r) + "; not written, the device goes without");
      report_.absent_writes.push_back({w.index, w.subindex, w.value});
      return true;
    }
    if (!r.ok()) return fail_sdo(doing, r);
    if (!w.read_back) return true;
    std::uint32_t got = 0;
    if (!read(w.index, w.subindex, w.size, "reading back " + w.what, got)) return false;
    const std::uint32_t mask = w.size >= 4 ? 0xFFFFFFFFu : (1u << (8 * w.size)) - 1;
    if (((got ^ w.value) & mask) != 0) {
      return fail("reading back " + w.what, w.index, w.subindex,
                  "reads " + hex(got & mask, 2 * w.size) + " after writing " +
                      hex(w.value & mask, 2 * w.size));
    }
    return true;
  }

  bool check_identity_field(std::uint8_t sub, const char* what, std::uint32_t expected,
                            std::optional<std::uint32_t>& out) {
    std::uint32_t v = 0;
    const std::string doing = std::string("checking identity, ") + what;
    if (!read(0x1018, sub, 4, doing, v)) return false;
    out = v;
    if (v != expected) {
      return fail(doing, 0x1018, sub,
                  std::string(what) + " is " + hex(v, 8) + ", expected " + hex(expected, 8));
    }
    return true;
  }

  bool check_identity(const IdentityCheck& id) {
    if (!check_identity_field(1, "vendor id", id.vendor_id, report_.vendor_id)) return false;
    if (!check_identity_field(2, "product code", id.product_code, report_.product_code)) {
      return false;
    }
    return !id.revision ||
           check_identity_field(3, "revision number", *id.revision, report_.revision);
  }

  bool configure_pdo(const PdoCommissioning& pdo) {
    const std::string name = pdo_name(pdo);
    const std::uint16_t comm = communication_index(pdo);
    const std::uint16_t map = mapping_index(pdo);
    const std::uint32_t cob = pdo_cob_id(pdo, plan_.node);
    if (!write(comm, 1, cob | kPdoInvalidBit, 4, "disabling " + name + " (COB-ID valid bit)")) {
      return false;
    }
    if (!pdo.enabled) return true;
    if (!write(comm, 2, pdo.transmission_type, 1, "writing " + name + " transmission type")) {
      return false;
    }
    if (!write(map, 0, 0, 1, "clearing " + name + " mapping (sub 0 = 0)")) return false;
    for (std::size_t i = 0; i < pdo.entries.size(); ++i) {
      const std::uint32_t v = pdo.entries[i].mapping_value();
      if (!write(map, static_cast<std::uint8_t>(i + 1), v, 4,
                 "writing " + name + " mapping entry " + std::to_string(i + 1))) {
        return false;
      }
    }
    if (!write(map, 0, static_cast<std::uint32_t>(pdo.entries.size()), 1,
               "writing " + name + " mapping count")) {
      return false;
    }
    return write(comm, 1, cob, 4, "enabling " + name + " (COB-ID valid bit)");
  }

  bool set_mode(std::int8_t mode) {
    std::uint32_t displayed = 0;
    if (!read(0x6061, 0, 1, "reading the mode of operation display", displayed)) return false;
    report_.mode_displayed = static_cast<std::int8_t>(displayed);
    if (!cia402::mode_change_needed(mode, static_cast<std::int8_t>(displayed))) return true;
    if (plan_.mode_change.clear_halt_before_mode_change) {
      std::uint32_t cw = 0;
      if (!read(0x6040, 0, 2, "reading the controlword before the mode change", cw)) return false;
      const std::uint16_t wanted =
          cia402::controlword_before_mode_change(static_cast<std::uint16_t>(cw), plan_.mode_change);
      if (wanted != cw &&
          !write(0x6040, 0, wanted, 2, "clearing the halt bit before the mode change")) {
        return false;
      }
    }
    if (!write(0x6060, 0, static_cast<std::uint8_t>(mode), 1, "writing the mode of operation")) {
      return false;
    }
    for (unsigned attempt = 0; attempt < plan_.mode_display_attempts; ++attempt) {
      if (!read(0x6061, 0, 1, "checking the mode of operation display", displayed)) return false;
      report_.mode_displayed = static_cast<std::int8_t>(displayed);
      if (static_cast<std::int8_t>(displayed) == mode) return true;
    }
    return fail("checking the mode of operation display", 0x6061, 0,
                "shows " + std::to_string(static_cast<int>(static_cast<std::int8_t>(displayed))) +
                    " after " + std::to_string(plan_.mode_display_attempts) + " reads, expected " +
                    std::to_string(static_cast<int>(mode)) + " as written to 0x6060:00");
  }

  CanBus& bus_;
  const NodeCommissioning& plan_;
  const CommissioningOptions& options_;
  co::SdoClient client_;
  CommissioningReport report_;
};

}  // namespace

std::optional<std::uint32_t> CommissioningReport::value(std::uint16_t index,
                                                        std::uint8_t subindex) const {
  for (const ObjectValue& v : values_read) {
    if (v.index == index && v.subindex == subindex) return v.value;
  }
  return std::nullopt;
}

std::vector<std::string> check_plan(const NodeCommissioning& plan) {
  std::vector<std::string> issues;
  const std::string who = "commissioning of node " + std::to_string(plan.node) +
                          (plan.name.empty() ? "" : " (" + plan.name + ")") + ": ";
  if (!co::is_valid_node_id(plan.node)) issues.push_back(who + "node id is outside 1..127");
  for (const PdoCommissioning& pdo : plan.pdos) {
    const std::string name = pdo_name(pdo);
    if (pdo.number < 1 || pdo.number > 512) {
      issues.push_back(who + name + ": PDO number must be 1..512");
      continue;
    }
    if (pdo.cob_id == 0 && pdo.number > 4) {
      issues.push_back(who + name + ": no predefined COB-ID beyond PDO 4, give cob_id");
    }
    if ((pdo.cob_id & 0x3FFFF800u) != 0) {
      issues.push_back(who + name + ": cob_id " + hex(pdo.cob_id, 8) +
                       " is not an 11-bit identifier");
    }
    if (!pdo.enabled) continue;
    if (pdo.entries.empty()) issues.push_back(who + name + ": an enabled PDO needs entries");
    std::size_t bits = 0;
    for (const co::PdoEntry& e : pdo.entries) {
      if (e.bit_length == 0 || e.bit_length > 32) {
        issues.push_back(who + name + ": entry " + hex(e.index, 4) + " has bit length " +
                         std::to_string(e.bit_length) + " (1..32)");
      }
      bits += e.bit_length;
    }
    if (bits > 64) {
      issues.push_back(who + name + ": mapping has " + std::to_string(bits) +
                       " bits, a CAN frame holds 64");
    }
  }
  for (const SdoValueWrite& w : plan.writes) {
    if (w.size != 1 && w.size != 2 && w.size != 4) {
      issues.push_back(who + "write of " + object_name(w.index, w.subindex) + " has size " +
                       std::to_string(w.size) + " (1, 2 or 4)");
    }
  }
  for (const SdoValueRead& r : plan.reads) {
    if (r.size != 1 && r.size != 2 && r.size != 4) {
      issues.push_back(who + "read of " + object_name(r.index, r.subindex) + " has size " +
                       std::to_string(r.size) + " (1, 2 or 4)");
    }
  }
  for (const HeartbeatConsumerTime& c : plan.heartbeat_consumers) {
    if (!co::is_valid_node_id(c.producer) || c.time_ms == 0) {
      issues.push_back(who +
                       "heartbeat consumer entry needs a producer node 1..127 and a time > 0");
    }
  }
  if (plan.mode_of_operation && plan.mode_display_attempts == 0) {
    issues.push_back(who + "mode_display_attempts must be at least 1");
  }
  return issues;
}

CommissioningReport commission_node(CanBus& bus, const NodeCommissioning& plan,
                                    const CommissioningOptions& options) {
  const std::vector<std::string> issues = check_plan(plan);
  if (!issues.empty()) {
    std::string all;
    for (const std::string& i : issues) all += (all.empty() ? "" : "; ") + i;
    throw std::invalid_argument(all);
  }
  if (options.sdo_response_timeout.count() <= 0) {
    throw std::invalid_argument("commissioning: SDO response timeout must be > 0");
  }
  return Run(bus, plan, options).run();
}

std::vector<PdoCommissioning> cia402_pdos(const Cia402DriveConfig& drive) {
  auto entries = [](const co::PdoMapping& m) {
    return std::vector<co::PdoEntry>(m.entries().begin(), m.entries().end());
  };
  return {
      {PdoDirection::kTpdo, 1, drive.tpdo1_cob_id, true, 1, entries(cia402_tpdo1_mapping())},
      {PdoDirection::kTpdo, 2, drive.tpdo2_cob_id, true, 1, entries(cia402_tpdo2_mapping())},
      {PdoDirection::kRpdo, 1, drive.rpdo1_cob_id, true, 1,
       entries(cia402_rpdo1_mapping(drive.mode))},
  };
}

std::vector<PdoCommissioning> cia410_pdos(std::uint32_t tpdo1_cob_id) {
  const co::PdoMapping m = cia410_tpdo1_mapping();
  return {{PdoDirection::kTpdo, 1, tpdo1_cob_id, true, 1,
           std::vector<co::PdoEntry>(m.entries().begin(), m.entries().end())}};
}

std::vector<PdoCommissioning> cia401_pdos(std::uint32_t tpdo1_cob_id) {
  return {{PdoDirection::kTpdo, 1, tpdo1_cob_id, true, 1, {co::PdoEntry::u8(0x6000, 1)}}};
}

}  // namespace antisway::drivers
