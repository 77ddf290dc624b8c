#pragma once
// The object dictionary of one simulated CANopen node (CiA 301 7.4): entries addressed by index
// and sub-index, each with a data type, an access type, a value and an optional allowed range or
// set of values. The SDO server reads and writes it as little-endian bytes with the CiA 301
// checks (and abort codes); the device reads and writes its own objects directly.
//
// Entries live in a std::map, so references to them stay valid and lookups do not allocate: the
// devices and the PDO channels keep OdEntry pointers and use them in the 1 kHz path.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace antisway::drivers::canopen {

enum class OdType : std::uint8_t {
  kBoolean,
  kInteger8,
  kInteger16,
  kInteger32,
  kUnsigned8,
  kUnsigned16,
  kUnsigned32,
  kVisibleString,
};

// CiA 301 access types: const and ro both refuse writes (0x06010002); wo refuses reads.
enum class OdAccess : std::uint8_t { kRw, kRo, kWo, kConst };

// Size in bytes (0 for strings, whose size is their length).
std::size_t od_type_size(OdType type);
bool od_type_is_signed(OdType type);
std::int64_t od_type_min(OdType type);
std::int64_t od_type_max(OdType type);

struct OdEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  OdType type = OdType::kUnsigned8;
  OdAccess access = OdAccess::kRo;
  bool pdo_mappable = false;
  std::int64_t value = 0;  // integer types
  std::int64_t default_value = 0;
  std::optional<std::int64_t> min, max;  // inclusive, SDO writes only (0x06090032 / 0x06090031)
  std::vector<std::int64_t> allowed;  // if not empty, SDO writes must be one of these (0x06090030)
  std::string text, default_text;     // kVisibleString
  std::size_t text_capacity = 0;      // longest string a write may store
  std::string name;

  bool readable() const { return access != OdAccess::kWo; }
  bool writable() const { return access == OdAccess::kRw || access == OdAccess::kWo; }
  std::size_t size() const;  // bytes of the current value
  std::uint8_t bit_length() const { return static_cast<std::uint8_t>(8 * od_type_size(type)); }
};

class ObjectDictionary {
 public:
  // Called before an SDO write is committed (after the generic checks); returns 0 to accept or
  // the CiA 301 abort code to refuse it.
  using WriteValidator = std::function<std::uint32_t(const OdEntry& entry, std::int64_t value)>;
  // Called after an SDO write was committed.
  using WriteObserver = std::function<void(const OdEntry& entry)>;

  // Adds an integer object; throws std::invalid_argument on a duplicate or a value that does not
  // fit the type. Returns the entry so the caller can set a range or the mappable flag.
  OdEntry& add(std::uint16_t index, std::uint8_t subindex, OdType type, OdAccess access,
               std::int64_t value, std::string name);
  OdEntry& add_string(std::uint16_t index, std::uint8_t subindex, OdAccess access, std::string text,
                      std::string name, std::size_t capacity = 0);

  OdEntry* find(std::uint16_t index, std::uint8_t subindex);
  const OdEntry* find(std::uint16_t index, std::uint8_t subindex) const;
  // Like find(), but throws std::out_of_range naming the object (for the device's own set-up).
  OdEntry& at(std::uint16_t index, std::uint8_t subindex);
  bool has_index(std::uint16_t index) const;

  // The checks an SDO access makes before any data moves: 0 or the abort code.
  std::uint32_t check_read(std::uint16_t index, std::uint8_t subindex) const;
  std::uint32_t check_write(std::uint16_t index, std::uint8_t subindex) const;

  // SDO upload: the value as little-endian bytes into `out` (large enough for the object), its
  // size into `size`. Returns 0 or the abort code.
  std::uint32_t read_bytes(std::uint16_t index, std::uint8_t subindex, std::span<std::uint8_t> out,
                           std::size_t& size) const;
  // SDO download with every CiA 301 check: existence, access, length, range, validator.
  std::uint32_t write_bytes(std::uint16_t index, std::uint8_t subindex,
                            std::span<const std::uint8_t> data);
  // The largest number of bytes an upload of this object can need.
  std::size_t max_size(std::uint16_t index, std::uint8_t subindex) const;

  // Restores the default values of indices first..last (NMT reset communication / application).
  void restore_defaults(std::uint16_t first_index, std::uint16_t last_index);

  void set_write_validator(WriteValidator validator) { validator_ = std::move(validator); }
  void set_write_observer(WriteObserver observer) { observer_ = std::move(observer); }

  std::size_t size() const { return entries_.size(); }

 private:
  static constexpr std::uint32_t key(std::uint16_t index, std::uint8_t subindex) {
    return (std::uint32_t{index} << 8) | subindex;
  }
  std::map<std::uint32_t, OdEntry> entries_;
  WriteValidator validator_;
  WriteObserver observer_;
};

}  // namespace antisway::drivers::canopen
