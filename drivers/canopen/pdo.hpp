#pragma once
// PDO payloads from a mapping (CiA 301 7.4.8): entries packed from bit 0 of byte 0 upwards,
// each little-endian, as the mapping objects 0x1600.. / 0x1A00.. list them (value 0xIIIISSLL:
// index, sub-index, bit length). Encode and decode touch no heap and never throw; a frame whose
// length does not match the mapping is a status, not a crash.

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>

#include "drivers/can/can_frame.hpp"

namespace antisway::drivers::canopen {

struct PdoEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t bit_length = 0;  // 1..32
  bool is_signed = false;       // from the object's data type (INTEGERn vs UNSIGNEDn)

  static constexpr PdoEntry u8(std::uint16_t i, std::uint8_t s) { return {i, s, 8, false}; }
  static constexpr PdoEntry i8(std::uint16_t i, std::uint8_t s) { return {i, s, 8, true}; }
  static constexpr PdoEntry u16(std::uint16_t i, std::uint8_t s) { return {i, s, 16, false}; }
  static constexpr PdoEntry i16(std::uint16_t i, std::uint8_t s) { return {i, s, 16, true}; }
  static constexpr PdoEntry u32(std::uint16_t i, std::uint8_t s) { return {i, s, 32, false}; }
  static constexpr PdoEntry i32(std::uint16_t i, std::uint8_t s) { return {i, s, 32, true}; }

  // The value written to a mapping sub-index, e.g. 0x60410010 for u16(0x6041, 0).
  constexpr std::uint32_t mapping_value() const {
    return (std::uint32_t{index} << 16) | (std::uint32_t{subindex} << 8) | bit_length;
  }
  static constexpr PdoEntry from_mapping_value(std::uint32_t value, bool is_signed) {
    return {static_cast<std::uint16_t>(value >> 16), static_cast<std::uint8_t>(value >> 8),
            static_cast<std::uint8_t>(value), is_signed};
  }

  std::int64_t min_value() const;
  std::int64_t max_value() const;
};

class PdoMapping {
 public:
  static constexpr std::size_t kMaxEntries = 64;  // CiA 301: sub-indices 1..64

  PdoMapping() = default;
  // Throws std::invalid_argument naming the entry if a bit length is 0 or above 32, or the
  // mapping exceeds 64 bits (CiA 301 abort 0x06040042 territory).
  PdoMapping(std::initializer_list<PdoEntry> entries);
  void add(const PdoEntry& entry);

  std::size_t size() const { return size_; }
  const PdoEntry& entry(std::size_t i) const { return entries_[i]; }
  std::span<const PdoEntry> entries() const { return {entries_.data(), size_}; }
  std::size_t total_bits() const { return total_bits_; }
  // The DLC a PDO with this mapping has.
  std::uint8_t byte_length() const { return static_cast<std::uint8_t>((total_bits_ + 7) / 8); }
  std::size_t bit_offset(std::size_t i) const { return offsets_[i]; }

 private:
  std::array<PdoEntry, kMaxEntries> entries_{};
  std::array<std::uint8_t, kMaxEntries> offsets_{};
  std::size_t size_ = 0;
  std::size_t total_bits_ = 0;
};

enum class PdoStatus {
  kOk,
  kFrameTooShort,    // DLC below the mapped length (CiA 301 EMCY 0x8210)
  kFrameTooLong,     // DLC above the mapped length (EMCY 0x8220)
  kWrongValueCount,  // values span size != number of entries
  kValueOutOfRange,  // a value does not fit its entry's type
  kRemoteFrame,      // an RTR frame has no payload
};

const char* to_string(PdoStatus status);

// Values are carried as int64_t, which holds every signed and unsigned type up to 32 bits.
// On error `frame` / `values` are left unchanged.
PdoStatus encode_pdo(const PdoMapping& mapping, std::span<const std::int64_t> values,
                     CanFrame& frame);
PdoStatus decode_pdo(const PdoMapping& mapping, const CanFrame& frame,
                     std::span<std::int64_t> values);

}  // namespace antisway::drivers::canopen
