#pragma once
// crane-sim's devices are CANopen slaves built on the drivers' slave side
// (drivers/canopen/slave_node, object_dictionary, sdo_server): its names, imported once into
// crane-sim's namespace so that the device code reads as before.

#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/object_dictionary.hpp"
#include "drivers/canopen/slave_node.hpp"

namespace antisway::crane_sim {

using drivers::CanBus;
using drivers::CanFrame;
using drivers::canopen::NmtState;
using drivers::canopen::NodeCommSettings;
using drivers::canopen::NodeId;
using drivers::canopen::NodeIdentity;
using drivers::canopen::ObjectDictionary;
using drivers::canopen::OdAccess;
using drivers::canopen::OdEntry;
using drivers::canopen::OdType;
using drivers::canopen::SlaveNode;
namespace error_register = drivers::canopen::error_register;

}  // namespace antisway::crane_sim
