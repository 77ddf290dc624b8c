#pragma once
// CiA 301 (v4.2.0, 7.3.5, table 72): the 11-bit CAN-IDs reserved for NMT, SYNC/EMCY's range,
// TIME, the SDOs' default channels and NMT error control. A PDO or SDO channel configured on one
// of them would collide with those services (a TPDO on 0x581 reads as an SDO response to every
// client), so a write of such a COB-ID into a valid channel is refused.

#include <cstdint>

namespace antisway::drivers::canopen {

constexpr bool is_restricted_can_id(std::uint32_t id) {
  return id == 0x000 || (id >= 0x001 && id <= 0x07F) || (id >= 0x101 && id <= 0x180) ||
         (id >= 0x581 && id <= 0x5FF) || (id >= 0x601 && id <= 0x67F) ||
         (id >= 0x6E0 && id <= 0x6FF) || (id >= 0x701 && id <= 0x77F) ||
         (id >= 0x780 && id <= 0x7FF);
}

}  // namespace antisway::drivers::canopen
