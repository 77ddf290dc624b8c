#include "daemon/app/commission_nodes.hpp"

#include <spdlog/spdlog.h>

#include "common/rt/rt_thread.hpp"
#include "daemon/app/daemon_run.hpp"
#include "daemon/config/can_plans.hpp"

namespace antisway::app {

bool commission_nodes(const config::DaemonConfig& config, drivers::CanBus& bus,
                      SimulatedPlant* plant, std::vector<drivers::CommissioningReport>& reports) {
  drivers::CommissioningOptions options = config::commissioning_options(config.can);
  if (plant != nullptr)
    options.sdo.idle = [plant] { plant->poll(rt::monotonic_tick_clock().now_ns()); };
  options.sdo.other_frames = [](const drivers::CanFrame&) {};  // boot-ups, heartbeats
  for (const drivers::NodeCommissioning& plan : config::commissioning_plans(config.can)) {
    reports.push_back(drivers::commission_node(bus, plan, options));
    for (const std::string& note : reports.back().notes) spdlog::info("commissioning: {}", note);
    for (const std::string& w : reports.back().warnings) spdlog::warn("commissioning: {}", w);
    if (!reports.back().ok) {
      spdlog::error("commissioning: {}", reports.back().error);
      return false;
    }
    spdlog::info("commissioned {} (node {}, {} SDO transfers)", plan.name, plan.node,
                 reports.back().sdo_transfers);
  }
  return true;
}

}  // namespace antisway::app
