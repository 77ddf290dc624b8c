// SDO commissioning of every configured node, one after the other, as antiswayd does it before
// any thread starts, and as `--commission-only` does it before reading everything back. Blocking.
#pragma once

#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "drivers/can/can_bus.hpp"
#include "drivers/devices/commissioning.hpp"

namespace antisway::app {

class SimulatedPlant;

// The reports of the nodes commissioned, in the configuration's order; it stops at the first
// node that fails (its report last, ok false), logging the error. With a plant, the plant is
// polled while waiting for SDO answers (antiswayd-sim). True when every node was commissioned.
bool commission_nodes(const config::DaemonConfig& config, drivers::CanBus& bus,
                      SimulatedPlant* plant, std::vector<drivers::CommissioningReport>& reports);

}  // namespace antisway::app
