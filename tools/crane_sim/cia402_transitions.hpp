#pragma once
// The CiA 402 device control commands (IEC 61800-7-201, "power drive system" state machine) as
// one pure table, shared by the travel drive (Drive402) and the hoist drive (Hoist402): which
// states a controlword leads through from a state that is not Fault. The caller enters them in
// order (each with its own side effects), handles Fault and the fault reset edge itself, and
// ignores a controlword with bit 7 set outside Fault (no device control command then).

#include <array>
#include <cstdint>

#include "drivers/devices/cia402_state.hpp"

namespace antisway::crane_sim {

struct Cia402Transitions {
  std::array<drivers::cia402::State, 2> to{};
  int count = 0;  // 0: the controlword changes nothing here
};

// quick_stop_option: 0x605A (0: a quick stop disables at once; 5, 6: enable operation leaves
// quick stop active, transition 16).
Cia402Transitions cia402_transitions(drivers::cia402::State from, std::uint16_t controlword,
                                     std::int64_t quick_stop_option);

}  // namespace antisway::crane_sim
