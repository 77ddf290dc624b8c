#include "daemon/app/commission_check.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <utility>

#include "common/rt/rt_thread.hpp"
#include "daemon/app/commission_nodes.hpp"
#include "daemon/app/daemon_run.hpp"
#include "daemon/config/can_bus_load.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/core/daemon_assembly.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/canopen/nmt.hpp"
#include "drivers/canopen/sdo_blocking.hpp"
#include "drivers/canopen/sync.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia402_state.hpp"

namespace antisway::app {

namespace co = drivers::canopen;

namespace {

using drivers::kPdoInvalidBit;
// A COB-ID object is compared on its valid bit and the 11-bit identifier: bit 30 (RTR allowed)
// is the device's own, and a device may report it either way.
constexpr std::uint32_t kCobIdMask = kPdoInvalidBit | 0x7FFu;

std::int64_t now_ns() { return rt::monotonic_tick_clock().now_ns(); }

ReadBack object(const drivers::NodeCommissioning& plan, std::uint16_t index, std::uint8_t sub,
                std::uint32_t value, std::string what, std::uint32_t mask = 0xFFFFFFFF) {
  ReadBack r;
  r.node_name = plan.name;
  r.index = index;
  r.subindex = sub;
  r.written = value;
  r.mask = mask;
  r.what = std::move(what);
  return r;
}

std::uint32_t little_endian(const std::vector<std::uint8_t>& bytes) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < bytes.size() && i < 4; ++i) v |= std::uint32_t{bytes[i]} << (8 * i);
  return v;
}

co::BlockingSdoOptions sdo_options(SimulatedPlant* plant) {
  co::BlockingSdoOptions o;
  if (plant != nullptr) o.idle = [plant] { plant->poll(now_ns()); };
  o.other_frames = [](const drivers::CanFrame&) {};
  return o;
}

bool read_object(co::SdoClient& client, std::uint16_t index, std::uint8_t sub,
                 const co::BlockingSdoOptions& options, std::uint32_t& value, std::string& error) {
  std::vector<std::uint8_t> bytes;
  const co::SdoResult r = co::sdo_upload(client, index, sub, bytes, options);
  if (!r.ok()) {
    error = co::describe(r);
    return false;
  }
  value = little_endian(bytes);
  return true;
}

// The cyclic traffic of the loop with the drive held disabled, counted frame by frame.
void measure_bus_load(const config::DaemonConfig& config,
                      const std::vector<drivers::CommissioningReport>& reports,
                      drivers::CanBus& bus, const CommissionCheckOptions& options,
                      CommissionCheckResult& result) {
  const core::RtCycleConfig cycle =
      core::make_rt_cycle_config(config.can, config.controller, reports);
  const drivers::Cia402Drive drive(cycle.drive);
  co::SyncProducer sync(cycle.sync_counter_overflow);
  co::HeartbeatProducer heartbeat(cycle.master_node, cycle.master_heartbeat_period_ns);
  const auto period =
      std::chrono::nanoseconds(static_cast<std::int64_t>(config.can.sync_period_s * 1e9));
  const std::int64_t start_ns = now_ns();
  const auto window_ns = static_cast<std::int64_t>(options.bus_load_window_s * 1e9);
  std::uint64_t frames = 0, bits = 0;
  const auto count = [&](const drivers::CanFrame& f) {
    ++frames;
    bits += config::can_frame_bits_worst_case(f.len);
  };
  const auto send = [&](const drivers::CanFrame& f) {
    if (bus.send(f) == drivers::SendResult::kSent) count(f);
  };
  auto next = std::chrono::steady_clock::now();
  while (now_ns() - start_ns < window_ns) {
    drivers::CanFrame rpdo;
    drive.encode_rpdo1(drivers::cia402::controlword::kDisableVoltage, 0.0, 0.0, rpdo);
    send(rpdo);
    send(sync.next_frame());
    if (cycle.master_heartbeat_period_ns > 0) {
      if (auto hb =
              heartbeat.poll(static_cast<std::uint64_t>(now_ns()), co::NmtState::kOperational)) {
        send(*hb);
      }
    }
    if (options.plant != nullptr) options.plant->poll(now_ns());
    next += period;
    std::this_thread::sleep_until(next);
    drivers::CanFrame f;
    while (bus.receive(f)) count(f);
  }
  const double seconds = static_cast<double>(now_ns() - start_ns) * 1e-9;
  result.measured_frames_per_s = static_cast<double>(frames) / seconds;
  result.measured_load = static_cast<double>(bits) / seconds / config.can.bitrate_bps;
  result.estimated_load = config::bus_load(config.can, config.can.sync_period_s);
}

}  // namespace

bool CommissionCheckResult::all_read_back() const {
  return commissioned && std::all_of(read_back.begin(), read_back.end(),
                                     [](const ReadBack& r) { return r.matches(); });
}

std::vector<ReadBack> expected_objects(const drivers::NodeCommissioning& plan,
                                       const drivers::CommissioningReport* report) {
  std::vector<ReadBack> out;
  for (const drivers::PdoCommissioning& pdo : plan.pdos) {
    const std::string name = drivers::pdo_name(pdo);
    const std::uint16_t comm = drivers::communication_index(pdo);
    const std::uint16_t map = drivers::mapping_index(pdo);
    const std::uint32_t id = drivers::pdo_cob_id(pdo, plan.node);
    out.push_back(object(plan, comm, 1, pdo.enabled ? id : id | kPdoInvalidBit,
                         name + (pdo.enabled ? " COB-ID" : " COB-ID (invalid: unused)"),
                         kCobIdMask));
    if (!pdo.enabled) continue;
    out.push_back(object(plan, comm, 2, pdo.transmission_type, name + " transmission type"));
    out.push_back(object(plan, map, 0, static_cast<std::uint32_t>(pdo.entries.size()),
                         name + " mapping count"));
    for (std::size_t i = 0; i < pdo.entries.size(); ++i) {
      out.push_back(object(plan, map, static_cast<std::uint8_t>(i + 1),
                           pdo.entries[i].mapping_value(),
                           name + " mapping entry " + std::to_string(i + 1)));
    }
  }
  if (report != nullptr) {
    for (const drivers::ObjectValue& v : report->unused_pdos_invalid) {
      const bool tpdo = v.index >= 0x1800;
      const unsigned number = v.index - (tpdo ? 0x1800u : 0x1400u) + 1;
      out.push_back(object(plan, v.index, v.subindex, v.value,
                           std::string(tpdo ? "TPDO" : "RPDO") + std::to_string(number) +
                               " COB-ID (invalid: not used by the daemon)",
                           kCobIdMask));
    }
  }
  for (const drivers::SdoValueWrite& w : plan.writes) {
    const bool absent =
        report != nullptr && std::any_of(report->absent_writes.begin(), report->absent_writes.end(),
                                         [&](const drivers::ObjectValue& a) {
                                           return a.index == w.index && a.subindex == w.subindex;
                                         });
    if (absent) continue;
    const std::uint32_t mask = w.size >= 4 ? 0xFFFFFFFFu : (1u << (8 * w.size)) - 1;
    out.push_back(object(plan, w.index, w.subindex, w.value & mask, w.what, mask));
  }
  if (plan.heartbeat_producer_ms) {
    out.push_back(object(plan, 0x1017, 0, *plan.heartbeat_producer_ms, "heartbeat producer ms"));
  }
  for (std::size_t i = 0; i < plan.heartbeat_consumers.size(); ++i) {
    const drivers::HeartbeatConsumerTime& c = plan.heartbeat_consumers[i];
    out.push_back(object(plan, 0x1016, static_cast<std::uint8_t>(i + 1),
                         (std::uint32_t{c.producer} << 16) | c.time_ms,
                         "heartbeat consumer (node << 16 | ms)"));
  }
  if (plan.mode_of_operation) {
    out.push_back(object(plan, 0x6061, 0, static_cast<std::uint8_t>(*plan.mode_of_operation),
                         "mode of operation display (as written to 0x6060)", 0xFF));
  }
  return out;
}

CommissionCheckResult run_commission_check(const config::DaemonConfig& config, drivers::CanBus& bus,
                                           const CommissionCheckOptions& options) {
  CommissionCheckResult result;
  if (options.plant != nullptr) options.plant->power_on(now_ns());
  result.commissioned = commission_nodes(config, bus, options.plant, result.reports);
  for (const drivers::NodeCommissioning& plan : config::commissioning_plans(config.can)) {
    result.node_names.push_back(plan.name);
  }
  if (!result.commissioned) return result;
  const drivers::CommissioningOptions commissioning = config::commissioning_options(config.can);
  const co::BlockingSdoOptions sdo = sdo_options(options.plant);
  const auto timeout_ns = static_cast<std::uint64_t>(commissioning.sdo_response_timeout.count());
  const std::vector<drivers::NodeCommissioning> plans = config::commissioning_plans(config.can);
  for (std::size_t i = 0; i < plans.size(); ++i) {
    const drivers::NodeCommissioning& plan = plans[i];
    co::SdoClient client(bus, plan.node, timeout_ns);
    const drivers::CommissioningReport* report =
        i < result.reports.size() ? &result.reports[i] : nullptr;
    for (ReadBack r : expected_objects(plan, report)) {
      r.read_ok = read_object(client, r.index, r.subindex, sdo, r.read, r.error);
      result.read_back.push_back(std::move(r));
    }
  }
  co::SdoClient drive(bus, config.can.drive.node.node_id, timeout_ns);
  const std::pair<std::uint16_t, const char*> limits[] = {
      {0x6072, "max torque (per mille of rated torque)"},
      {0x607F, "max profile velocity (drive velocity units)"},
      {0x6080, "max motor speed (rpm)"}};
  for (const auto& [index, what] : limits) {
    DriveLimit limit;
    limit.index = index;
    limit.what = what;
    limit.present = read_object(drive, limit.index, 0, sdo, limit.value, limit.error);
    result.drive_limits.push_back(limit);
  }
  measure_bus_load(config, result.reports, bus, options, result);
  // Nothing processes PDOs any more; the drive stays disabled (it was never enabled).
  bus.send(co::nmt_command_frame(co::NmtCommand::kEnterPreOperational, 0));
  if (options.plant != nullptr) options.plant->poll(now_ns());
  return result;
}

void print_commission_check(const CommissionCheckResult& result, std::FILE* out) {
  for (std::size_t i = 0; i < result.reports.size(); ++i) {
    const drivers::CommissioningReport& r = result.reports[i];
    const char* name = i < result.node_names.size() ? result.node_names[i].c_str() : "node";
    if (!r.ok) {
      std::fprintf(out, "%s (node %u): commissioning failed: %s\n", name, r.node, r.error.c_str());
      continue;
    }
    std::fprintf(out, "%s (node %u): identity vendor 0x%08X product 0x%08X revision 0x%08X\n", name,
                 r.node, r.vendor_id.value_or(0), r.product_code.value_or(0),
                 r.revision.value_or(0));
    for (const drivers::ObjectValue& v : r.values_read) {
      std::fprintf(out, "%s (node %u): read 0x%04X:%02X = %u\n", name, r.node, v.index, v.subindex,
                   v.value);
    }
    for (const std::string& note : r.notes) std::fprintf(out, "%s: %s\n", name, note.c_str());
    for (const std::string& w : r.warnings) std::fprintf(out, "%s: warning: %s\n", name, w.c_str());
  }
  if (!result.commissioned) {
    std::fputs("commissioning failed: nothing read back, the drive was not enabled\n", out);
    return;
  }
  std::size_t mismatches = 0;
  for (const ReadBack& r : result.read_back) {
    const char* verdict = r.matches() ? "ok" : r.read_ok ? "DIFFERS" : "NOT READ";
    mismatches += !r.matches();
    if (r.read_ok) {
      std::fprintf(out, "%-12s 0x%04X:%02X written 0x%08X read 0x%08X %-8s %s\n",
                   r.node_name.c_str(), r.index, r.subindex, r.written, r.read, verdict,
                   r.what.c_str());
    } else {
      std::fprintf(out, "%-12s 0x%04X:%02X written 0x%08X %-8s %s: %s\n", r.node_name.c_str(),
                   r.index, r.subindex, r.written, verdict, r.what.c_str(), r.error.c_str());
    }
  }
  for (const DriveLimit& l : result.drive_limits) {
    if (l.present) {
      std::fprintf(out, "drive limit 0x%04X %s: %u\n", l.index, l.what, l.value);
    } else {
      std::fprintf(out, "drive limit 0x%04X %s: not read (%s)\n", l.index, l.what, l.error.c_str());
    }
  }
  std::fprintf(out,
               "bus load measured: %.0f frames/s, %.1f %% at worst-case stuffing "
               "(configuration's estimate %.1f %%)\n",
               result.measured_frames_per_s, 100.0 * result.measured_load,
               100.0 * result.estimated_load);
  std::fprintf(out,
               "%zu objects read back, %zu differ or could not be read; the drive was not "
               "enabled; all nodes sent to NMT pre-operational\n",
               result.read_back.size(), mismatches);
}

}  // namespace antisway::app
