#pragma once
// Receive filter with the semantics of SocketCAN's struct can_filter (CAN_RAW_FILTER): a frame
// passes when (frame id & mask) == (filter id & mask), compared in the same id space.

#include <cstdint>
#include <span>

#include "drivers/can/can_frame.hpp"

namespace antisway::drivers {

struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // 0 passes everything
  bool extended = false;   // match 29-bit frames instead of 11-bit ones
  bool match_ide = true;   // when false, 11- and 29-bit frames both pass the id/mask test

  bool matches(const CanFrame& frame) const {
    if (match_ide && frame.extended != extended) return false;
    return (frame.id & mask) == (id & mask);
  }

  // Exactly one 11-bit identifier.
  static CanFilter exact(std::uint32_t cob_id) { return {cob_id, 0x7FFu, false, true}; }
};

// An empty filter list passes every frame; otherwise a frame passes if any filter matches.
inline bool passes_any(std::span<const CanFilter> filters, const CanFrame& frame) {
  if (filters.empty()) return true;
  for (const CanFilter& f : filters) {
    if (f.matches(frame)) return true;
  }
  return false;
}

}  // namespace antisway::drivers
