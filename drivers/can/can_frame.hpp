#pragma once
// CONTRACT (written before the implementation; the implementer may extend, not break, it).

#include <array>
#include <cstdint>

namespace antisway::drivers {

// A classical CAN 2.0A/B data frame (no CAN FD) as the protocol layers see it.
struct CanFrame {
  std::uint32_t id = 0;            // 11-bit (or 29-bit if extended) identifier, no flag bits
  std::uint8_t len = 0;            // 0..8
  bool extended = false;
  bool rtr = false;
  std::array<std::uint8_t, 8> data{};
  std::uint64_t timestamp_ns = 0;  // receive time (kernel time stamp where available), 0 if unknown
};

}  // namespace antisway::drivers
