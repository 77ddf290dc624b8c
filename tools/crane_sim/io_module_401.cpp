#include "tools/crane_sim/io_module_401.hpp"

#include <stdexcept>

namespace antisway::crane_sim {

IoModule401::IoModule401(CanBus& bus, const IoModuleSettings& settings,
                         const NodeIdentity& identity, const NodeCommSettings& comm)
    : SlaveNode(bus, settings.node, identity, comm), settings_(settings) {
  if (settings.forward_bit > 7 || settings.backward_bit > 7 ||
      settings.forward_bit == settings.backward_bit) {
    throw std::invalid_argument("I/O module: forward and backward bits must differ and be 0..7");
  }
  od().add(0x6000, 0, OdType::kUnsigned8, OdAccess::kConst, 1, "read input 8-bit: entries");
  inputs_ = &od().add(0x6000, 1, OdType::kUnsigned8, OdAccess::kRo, 0, "read input 1h to 8h");
  inputs_->pdo_mappable = true;
  define_tpdo(1, {0x60000108});
  finish_setup();
}

std::uint8_t IoModule401::button_bits(bool forward, bool backward) const {
  return static_cast<std::uint8_t>((forward ? 1u << settings_.forward_bit : 0u) |
                                   (backward ? 1u << settings_.backward_bit : 0u));
}

}  // namespace antisway::crane_sim
