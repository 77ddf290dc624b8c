#pragma once
// What crane-sim's two CiA 402 drives (Drive402, the travel drive; Hoist402, the hoist) share of
// the profile: the mode numbers of 0x6060, the controlword and statusword bits that are not part
// of the state machine's table (cia402_transitions), and the rounding of a physical value into an
// object of the dictionary.

#include <cmath>
#include <cstdint>

namespace antisway::crane_sim::cia402 {

inline constexpr std::int8_t kModePv = 3;  // profile velocity
inline constexpr std::int8_t kModeCsv = 9;
inline constexpr std::int8_t kModeCst = 10;

// Controlword bits beyond 0-3 (switch on, enable voltage, quick stop, enable operation).
inline constexpr std::uint16_t kCwFaultReset = 0x0080;
inline constexpr std::uint16_t kCwHalt = 0x0100;

// Statusword bits beyond the state pattern.
inline constexpr std::uint16_t kSwVoltageEnabled = 0x0010;
inline constexpr std::uint16_t kSwRemote = 0x0200;
inline constexpr std::uint16_t kSwTargetReached = 0x0400;
inline constexpr std::uint16_t kSwInternalLimit = 0x0800;
// CSV: the drive follows the command; PV: the speed is 0.
inline constexpr std::uint16_t kSwOperationModeSpecific = 0x1000;

// Rounded to nearest and held within [lo, hi]; NaN reads 0.
inline std::int64_t clamp_to(double v, std::int64_t lo, std::int64_t hi) {
  if (std::isnan(v)) return 0;
  const double r = std::round(v);
  if (r < static_cast<double>(lo)) return lo;
  if (r > static_cast<double>(hi)) return hi;
  return static_cast<std::int64_t>(r);
}

}  // namespace antisway::crane_sim::cia402
