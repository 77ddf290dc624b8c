#include "drivers/devices/hoist_pdos.hpp"

#include "drivers/devices/cia402_drive.hpp"

namespace antisway::drivers {

namespace co = canopen;

co::PdoMapping hoist_rpdo1_mapping() {
  return co::PdoMapping{co::PdoEntry::u16(0x6040, 0), co::PdoEntry::i32(0x60FF, 0)};
}

std::vector<PdoCommissioning> hoist_pdos(std::uint32_t tpdo1_cob_id, std::uint32_t tpdo2_cob_id,
                                         std::uint32_t rpdo1_cob_id) {
  auto entries = [](const co::PdoMapping& m) {
    return std::vector<co::PdoEntry>(m.entries().begin(), m.entries().end());
  };
  return {
      {PdoDirection::kTpdo, 1, tpdo1_cob_id, true, 1, entries(cia402_tpdo1_mapping())},
      {PdoDirection::kTpdo, 2, tpdo2_cob_id, true, 1, entries(cia402_tpdo2_mapping())},
      {PdoDirection::kRpdo, 1, rpdo1_cob_id, true, 1, entries(hoist_rpdo1_mapping())},
  };
}

}  // namespace antisway::drivers
