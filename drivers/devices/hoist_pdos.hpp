#pragma once
// The hoist drive's process data (CiA 402 in cyclic synchronous velocity mode): TPDO1 statusword
// 0x6041 + velocity actual 0x606C and TPDO2 position actual 0x6064 + torque actual 0x6077, as the
// travel drive's; RPDO1 controlword 0x6040 + target velocity 0x60FF (6 bytes: no torque offset,
// the hoist's own speed loop holds the load).

#include <cstdint>
#include <vector>

#include "drivers/canopen/pdo.hpp"
#include "drivers/devices/commissioning.hpp"

namespace antisway::drivers {

canopen::PdoMapping hoist_rpdo1_mapping();

// The three PDOs commissioning writes, each synchronous (transmission type 1).
std::vector<PdoCommissioning> hoist_pdos(std::uint32_t tpdo1_cob_id, std::uint32_t tpdo2_cob_id,
                                         std::uint32_t rpdo1_cob_id);

}  // namespace antisway::drivers
