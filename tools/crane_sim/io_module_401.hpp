#pragma once
// The simulated CiA 401 I/O module (node 3 by default) with the operator's two buttons.
//
// Objects: 0x6000 read input 8-bit: sub 0 = 1, sub 1 u8 ro (TPDO), bit 0 forward, bit 1
// backward by default (configurable). Default TPDO1 0x180+id: the input byte, synchronous.

#include <cstdint>

#include "tools/crane_sim/slave_side.hpp"

namespace antisway::crane_sim {

struct IoModuleSettings {
  NodeId node = 3;
  std::uint8_t forward_bit = 0;
  std::uint8_t backward_bit = 1;
  // The hoist's buttons (the daemon's hoist.up_bit / hoist.down_bit), read with a hoist only.
  std::uint8_t hoist_up_bit = 2;
  std::uint8_t hoist_down_bit = 3;
  // COB-ID of the "external buttons" frames (see crane_sim.hpp); 0 switches them off.
  std::uint32_t external_buttons_cob_id = 0x203;
};

class IoModule401 final : public SlaveNode {
 public:
  // Throws std::invalid_argument for bits above 7 or equal bits.
  IoModule401(CanBus& bus, const IoModuleSettings& settings, const NodeIdentity& identity,
              const NodeCommSettings& comm);

  void set_inputs(std::uint8_t bits) { inputs_->value = bits; }
  std::uint8_t inputs() const { return static_cast<std::uint8_t>(inputs_->value); }
  std::uint8_t button_bits(bool forward, bool backward) const;
  std::uint8_t hoist_bits(bool up, bool down) const;

 private:
  IoModuleSettings settings_;
  OdEntry* inputs_ = nullptr;
};

}  // namespace antisway::crane_sim
