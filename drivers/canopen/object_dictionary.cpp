#include "drivers/canopen/object_dictionary.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "drivers/canopen/sdo_abort.hpp"

namespace antisway::drivers::canopen {

namespace abort = sdo_abort;

std::size_t od_type_size(OdType type) {
  switch (type) {
    case OdType::kBoolean:
    case OdType::kInteger8:
    case OdType::kUnsigned8:
      return 1;
    case OdType::kInteger16:
    case OdType::kUnsigned16:
      return 2;
    case OdType::kInteger32:
    case OdType::kUnsigned32:
      return 4;
    case OdType::kVisibleString:
      return 0;
  }
  return 0;
}

bool od_type_is_signed(OdType type) {
  return type == OdType::kInteger8 || type == OdType::kInteger16 || type == OdType::kInteger32;
}

std::int64_t od_type_min(OdType type) {
  switch (type) {
    case OdType::kInteger8:
      return std::numeric_limits<std::int8_t>::min();
    case OdType::kInteger16:
      return std::numeric_limits<std::int16_t>::min();
    case OdType::kInteger32:
      return std::numeric_limits<std::int32_t>::min();
    default:
      return 0;
  }
}

std::int64_t od_type_max(OdType type) {
  switch (type) {
    case OdType::kBoolean:
      return 1;
    case OdType::kInteger8:
      return std::numeric_limits<std::int8_t>::max();
    case OdType::kInteger16:
      return std::numeric_limits<std::int16_t>::max();
    case OdType::kInteger32:
      return std::numeric_limits<std::int32_t>::max();
    case OdType::kUnsigned8:
      return std::numeric_limits<std::uint8_t>::max();
    case OdType::kUnsigned16:
      return std::numeric_limits<std::uint16_t>::max();
    case OdType::kUnsigned32:
      return std::numeric_limits<std::uint32_t>::max();
    case OdType::kVisibleString:
      return 0;
  }
  return 0;
}

std::size_t OdEntry::size() const {
  return type == OdType::kVisibleString ? text.size() : od_type_size(type);
}

namespace {

std::string object_name(std::uint16_t index, std::uint8_t subindex) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%04X sub %u", index, subindex);
  return buf;
}

}  // namespace

OdEntry& ObjectDictionary::add(std::uint16_t index, std::uint8_t subindex, OdType type,
                               OdAccess access, std::int64_t value, std::string name) {
  if (type == OdType::kVisibleString) {
    throw std::invalid_argument("object " + object_name(index, subindex) +
                                ": use add_string for strings");
  }
  if (value < od_type_min(type) || value > od_type_max(type)) {
    throw std::invalid_argument("object " + object_name(index, subindex) + " (" + name +
                                "): default value " + std::to_string(value) +
                                " does not fit its type");
  }
  OdEntry e;
  e.index = index;
  e.subindex = subindex;
  e.type = type;
  e.access = access;
  e.value = e.default_value = value;
  e.name = std::move(name);
  const auto [it, inserted] = entries_.emplace(key(index, subindex), std::move(e));
  if (!inserted) {
    throw std::invalid_argument("object " + object_name(index, subindex) + " defined twice");
  }
  return it->second;
}

OdEntry& ObjectDictionary::add_string(std::uint16_t index, std::uint8_t subindex, OdAccess access,
                                      std::string text, std::string name, std::size_t capacity) {
  OdEntry e;
  e.index = index;
  e.subindex = subindex;
  e.type = OdType::kVisibleString;
  e.access = access;
  e.text_capacity = std::max(capacity, text.size());
  e.text = e.default_text = std::move(text);
  e.name = std::move(name);
  const auto [it, inserted] = entries_.emplace(key(index, subindex), std::move(e));
  if (!inserted) {
    throw std::invalid_argument("object " + object_name(index, subindex) + " defined twice");
  }
  return it->second;
}

OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t subindex) {
  const auto it = entries_.find(key(index, subindex));
  return it == entries_.end() ? nullptr : &it->second;
}

const OdEntry* ObjectDictionary::find(std::uint16_t index, std::uint8_t subindex) const {
  const auto it = entries_.find(key(index, subindex));
  return it == entries_.end() ? nullptr : &it->second;
}

OdEntry& ObjectDictionary::at(std::uint16_t index, std::uint8_t subindex) {
  OdEntry* e = find(index, subindex);
  if (e == nullptr) {
    throw std::out_of_range("object " + object_name(index, subindex) + " is not in the dictionary");
  }
  return *e;
}

bool ObjectDictionary::has_index(std::uint16_t index) const {
  const auto it = entries_.lower_bound(key(index, 0));
  return it != entries_.end() && it->second.index == index;
}

std::uint32_t ObjectDictionary::check_read(std::uint16_t index, std::uint8_t subindex) const {
  const OdEntry* e = find(index, subindex);
  if (e == nullptr) {
    return has_index(index) ? abort::kSubIndexDoesNotExist : abort::kObjectDoesNotExist;
  }
  return e->readable() ? 0 : abort::kReadOfWriteOnly;
}

std::uint32_t ObjectDictionary::check_write(std::uint16_t index, std::uint8_t subindex) const {
  const OdEntry* e = find(index, subindex);
  if (e == nullptr) {
    return has_index(index) ? abort::kSubIndexDoesNotExist : abort::kObjectDoesNotExist;
  }
  return e->writable() ? 0 : abort::kWriteOfReadOnly;
}

std::uint32_t ObjectDictionary::read_bytes(std::uint16_t index, std::uint8_t subindex,
                                           std::span<std::uint8_t> out, std::size_t& size) const {
  if (const std::uint32_t code = check_read(index, subindex)) return code;
  const OdEntry& e = *find(index, subindex);
  size = e.size();
  if (out.size() < size) return abort::kOutOfMemory;
  if (e.type == OdType::kVisibleString) {
    std::copy(e.text.begin(), e.text.end(), out.begin());
  } else {
    const auto raw = static_cast<std::uint64_t>(e.value);
    for (std::size_t b = 0; b < size; ++b) out[b] = static_cast<std::uint8_t>(raw >> (8 * b));
  }
  return 0;
}

std::uint32_t ObjectDictionary::write_bytes(std::uint16_t index, std::uint8_t subindex,
                                            std::span<const std::uint8_t> data) {
  if (const std::uint32_t code = check_write(index, subindex)) return code;
  OdEntry& e = *find(index, subindex);
  if (e.type == OdType::kVisibleString) {
    if (data.size() > e.text_capacity) return abort::kLengthTooHigh;
    if (validator_) {
      if (const std::uint32_t code = validator_(e, 0)) return code;
    }
    e.text.assign(data.begin(), data.end());
    if (observer_) observer_(e);
    return 0;
  }
  const std::size_t n = od_type_size(e.type);
  if (data.size() != n) return abort::kLengthMismatch;
  std::uint64_t raw = 0;
  for (std::size_t b = 0; b < n; ++b) raw |= std::uint64_t{data[b]} << (8 * b);
  std::int64_t value = static_cast<std::int64_t>(raw);
  if (od_type_is_signed(e.type) && ((raw >> (8 * n - 1)) & 1u)) {
    value = static_cast<std::int64_t>(raw | ~((std::uint64_t{1} << (8 * n)) - 1));
  }
  if (e.type == OdType::kBoolean && value > 1) return abort::kInvalidValue;
  if (!e.allowed.empty() &&
      std::find(e.allowed.begin(), e.allowed.end(), value) == e.allowed.end()) {
    return abort::kInvalidValue;
  }
  if (e.max && value > *e.max) return abort::kValueTooHigh;
  if (e.min && value < *e.min) return abort::kValueTooLow;
  if (validator_) {
    if (const std::uint32_t code = validator_(e, value)) return code;
  }
  e.value = value;
  if (observer_) observer_(e);
  return 0;
}

std::size_t ObjectDictionary::max_size(std::uint16_t index, std::uint8_t subindex) const {
  const OdEntry* e = find(index, subindex);
  if (e == nullptr) return 0;
  return e->type == OdType::kVisibleString ? e->text_capacity : od_type_size(e->type);
}

void ObjectDictionary::restore_defaults(std::uint16_t first_index, std::uint16_t last_index) {
  for (auto it = entries_.lower_bound(key(first_index, 0));
       it != entries_.end() && it->second.index <= last_index; ++it) {
    it->second.value = it->second.default_value;
    it->second.text = it->second.default_text;
  }
}

}  // namespace antisway::drivers::canopen
