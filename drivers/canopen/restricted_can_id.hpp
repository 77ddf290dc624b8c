#pragma once
// CiA 301 v4.2.0, "restricted CAN-IDs": NMT (0x000), the default SDO channels (0x581.., 0x601..),
// NMT error control (0x701..) and the ranges the standard reserves. A PDO configured on one of them
// would collide with those services (a TPDO on 0x581 reads as node 1's SDO response to every
// client), so a write of such a COB-ID into a valid PDO is refused.

#include <cstdint>

namespace antisway::drivers::canopen {

constexpr bool is_restricted_can_id(std::uint32_t id) {
  return id == 0x000 || (id >= 0x001 && id <= 0x07F) || (id >= 0x101 && id <= 0x180) ||
         (id >= 0x581 && id <= 0x5FF) || (id >= 0x601 && id <= 0x67F) ||
         (id >= 0x6E0 && id <= 0x6FF) || (id >= 0x701 && id <= 0x77F) ||
         (id >= 0x780 && id <= 0x7FF);
}

}  // namespace antisway::drivers::canopen
