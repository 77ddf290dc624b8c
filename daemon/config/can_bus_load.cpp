#include "daemon/config/can_bus_load.hpp"

#include <cmath>
#include <stdexcept>

#include "drivers/canopen/cob_id.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"
#include "drivers/devices/hoist_pdos.hpp"

namespace antisway::config {

namespace co = drivers::canopen;

BusLoadEstimate estimate_bus_load(const CanConfig& c, double cycle_s) {
  if (!std::isfinite(cycle_s) || cycle_s <= 0.0) {
    throw std::invalid_argument("bus load: the cycle period must be finite and > 0");
  }
  if (!std::isfinite(c.bitrate_bps) || c.bitrate_bps <= 0.0) {
    throw std::invalid_argument("bus load: can.bitrate_bps must be finite and > 0");
  }
  BusLoadEstimate e;
  e.bitrate_bps = c.bitrate_bps;
  const double per_cycle = 1.0 / cycle_s;
  auto add = [&](std::string name, std::uint32_t id, std::size_t bytes, double per_s) {
    const auto n = static_cast<unsigned>(bytes);
    e.frames.push_back({std::move(name), id, n, per_s, can_frame_bits_worst_case(n)});
  };
  // The frame lengths are those of the mappings the drivers decode and commissioning writes.
  add("SYNC", co::kSyncCobId, 0, per_cycle);
  add("drive RPDO1", c.drive.rpdo1_cob_id,
      drivers::cia402_rpdo1_mapping(c.drive.mode).byte_length(), per_cycle);
  add("drive TPDO1", c.drive.tpdo1_cob_id, drivers::cia402_tpdo1_mapping().byte_length(),
      per_cycle);
  add("drive TPDO2", c.drive.tpdo2_cob_id, drivers::cia402_tpdo2_mapping().byte_length(),
      per_cycle);
  add("inclinometer TPDO1", c.inclinometer.tpdo1_cob_id,
      drivers::cia410_tpdo1_mapping().byte_length(), per_cycle);
  const bool io_on_bus = c.buttons.source == ButtonSource::kCan;
  if (io_on_bus) add("I/O module TPDO1", c.buttons.tpdo1_cob_id, 1, per_cycle);  // 0x6000:01
  if (c.hoist) {
    add("hoist RPDO1", c.hoist->rpdo1_cob_id, drivers::hoist_rpdo1_mapping().byte_length(),
        per_cycle);
    add("hoist TPDO1", c.hoist->tpdo1_cob_id, drivers::cia402_tpdo1_mapping().byte_length(),
        per_cycle);
    add("hoist TPDO2", c.hoist->tpdo2_cob_id, drivers::cia402_tpdo2_mapping().byte_length(),
        per_cycle);
  }
  auto heartbeat = [&](std::string name, co::NodeId node, std::uint16_t period_ms) {
    if (period_ms != 0) add(std::move(name), co::heartbeat_cob_id(node), 1, 1000.0 / period_ms);
  };
  heartbeat("master heartbeat", c.master_node_id, c.master_heartbeat_ms);
  heartbeat("drive heartbeat", c.drive.node.node_id, c.drive.node.heartbeat_producer_ms);
  heartbeat("inclinometer heartbeat", c.inclinometer.node.node_id,
            c.inclinometer.node.heartbeat_producer_ms);
  if (io_on_bus) {
    heartbeat("I/O module heartbeat", c.buttons.node.node_id, c.buttons.node.heartbeat_producer_ms);
  }
  if (c.hoist) {
    heartbeat("hoist heartbeat", c.hoist->node.node_id, c.hoist->node.heartbeat_producer_ms);
  }
  for (const BusLoadFrame& f : e.frames) e.bits_per_s += f.bits * f.frames_per_s;
  e.load = e.bits_per_s / e.bitrate_bps;
  return e;
}

double bus_load(const CanConfig& config, double cycle_s) {
  return estimate_bus_load(config, cycle_s).load;
}

}  // namespace antisway::config
