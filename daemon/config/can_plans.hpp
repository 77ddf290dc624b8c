#pragma once
// From the CAN configuration to what the drivers take: the SDO commissioning plan of each node,
// the master's heartbeat watch list, and the device drivers' configurations. Values that the
// configuration leaves to the device (the drive's rated torque 0x6076, the inclinometer's
// resolution 0x6000) are read during commissioning and taken from its report.

#include <cstdint>
#include <vector>

#include "daemon/config/can_config.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"
#include "drivers/devices/commissioning.hpp"
#include "drivers/devices/operator_inputs.hpp"

namespace antisway::config {

// Identity check, the reads the device must answer, PDOs (synchronous, transmission type 1),
// heartbeat producer time, the node's consumer entry for the master's heartbeat, and for the
// drive the mode of operation; then NMT start.
drivers::NodeCommissioning drive_commissioning(const CanConfig& config);
drivers::NodeCommissioning inclinometer_commissioning(const CanConfig& config);
drivers::NodeCommissioning io_module_commissioning(const CanConfig& config);
// The hoist drive's (node 4 by default): its three PDOs, the cycle period, mode 9. Throws
// std::invalid_argument for a configuration without a hoist.
drivers::NodeCommissioning hoist_commissioning(const CanConfig& config);
// Drive, inclinometer, the I/O module when the buttons come over CAN, and the hoist drive when
// there is one, in that order.
std::vector<drivers::NodeCommissioning> commissioning_plans(const CanConfig& config);
drivers::CommissioningOptions commissioning_options(const CanConfig& config);

// The nodes whose heartbeat the master watches (heartbeat_timeout_ms > 0).
struct HeartbeatWatch {
  drivers::canopen::NodeId node = 0;
  std::uint64_t timeout_ns = 0;
};
std::vector<HeartbeatWatch> heartbeat_watches(const CanConfig& config);

// `report` is the node's commissioning report; it is needed (std::invalid_argument naming the
// object otherwise) when the configuration says the value comes from the device.
drivers::Cia402DriveConfig drive_config(const CanConfig& config,
                                        const drivers::CommissioningReport* report = nullptr);
drivers::Cia410InclinometerConfig inclinometer_config(
    const CanConfig& config, const drivers::CommissioningReport* report = nullptr);
drivers::Cia401InputsConfig cia401_inputs_config(const CanConfig& config);
drivers::GpioInputsConfig gpio_inputs_config(const CanConfig& config);

}  // namespace antisway::config
