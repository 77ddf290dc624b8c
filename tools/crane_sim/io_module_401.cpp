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
  const unsigned travel = (1u << settings.forward_bit) | (1u << settings.backward_bit);
  if (settings.hoist_up_bit > 7 || settings.hoist_down_bit > 7 ||
      settings.hoist_up_bit == settings.hoist_down_bit ||
      (travel & ((1u << settings.hoist_up_bit) | (1u << settings.hoist_down_bit))) != 0) {
    throw std::invalid_argument(
        "I/O module: the hoist's up and down bits must differ from each other and from the "
        "travel bits, and be 0..7");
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

std::uint8_t IoModule401::hoist_bits(bool up, bool down) const {
  return static_cast<std::uint8_t>((up ? 1u << settings_.hoist_up_bit : 0u) |
                                   (down ? 1u << settings_.hoist_down_bit : 0u));
}

}  // namespace antisway::crane_sim
