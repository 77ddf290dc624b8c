#include "drivers/canopen/pdo.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace antisway::drivers::canopen {

std::int64_t PdoEntry::min_value() const {
  return is_signed ? -(std::int64_t{1} << (bit_length - 1)) : 0;
}

std::int64_t PdoEntry::max_value() const {
  return is_signed ? (std::int64_t{1} << (bit_length - 1)) - 1
                   : (std::int64_t{1} << bit_length) - 1;
}

PdoMapping::PdoMapping(std::initializer_list<PdoEntry> entries) {
  for (const PdoEntry& e : entries) add(e);
}

void PdoMapping::add(const PdoEntry& entry) {
  char name[48];
  std::snprintf(name, sizeof(name), "PDO mapping entry %zu (0x%04X sub %u)", size_ + 1,
                static_cast<unsigned>(entry.index), static_cast<unsigned>(entry.subindex));
  if (entry.bit_length == 0 || entry.bit_length > 32) {
    throw std::invalid_argument(std::string(name) + ": bit length " +
                                std::to_string(entry.bit_length) + " is outside 1..32");
  }
  if (size_ == kMaxEntries) {
    throw std::invalid_argument(std::string(name) + ": more than 64 entries");
  }
  if (total_bits_ + entry.bit_length > 64) {
    throw std::invalid_argument(std::string(name) + ": mapping would be " +
                                std::to_string(total_bits_ + entry.bit_length) +
                                " bits, a PDO holds 64");
  }
  entries_[size_] = entry;
  offsets_[size_] = static_cast<std::uint8_t>(total_bits_);
  ++size_;
  total_bits_ += entry.bit_length;
}

const char* to_string(PdoStatus status) {
  switch (status) {
    case PdoStatus::kOk:
      return "ok";
    case PdoStatus::kFrameTooShort:
      return "PDO shorter than its mapping";
    case PdoStatus::kFrameTooLong:
      return "PDO longer than its mapping";
    case PdoStatus::kWrongValueCount:
      return "number of values does not match the mapping";
    case PdoStatus::kValueOutOfRange:
      return "value out of range for its mapped type";
    case PdoStatus::kRemoteFrame:
      return "remote frame instead of PDO data";
  }
  return "unknown PDO status";
}

namespace {

std::uint64_t mask_of(unsigned bits) {
  return bits == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
}

}  // namespace

PdoStatus encode_pdo(const PdoMapping& mapping, std::span<const std::int64_t> values,
                     CanFrame& frame) {
  if (values.size() != mapping.size()) return PdoStatus::kWrongValueCount;
  std::uint64_t payload = 0;
  for (std::size_t i = 0; i < mapping.size(); ++i) {
    const PdoEntry& e = mapping.entry(i);
    if (values[i] < e.min_value() || values[i] > e.max_value()) {
      return PdoStatus::kValueOutOfRange;
    }
    payload |= (static_cast<std::uint64_t>(values[i]) & mask_of(e.bit_length))
               << mapping.bit_offset(i);
  }
  frame.len = mapping.byte_length();
  frame.rtr = false;
  frame.data.fill(0);
  for (std::size_t b = 0; b < frame.len; ++b) {
    frame.data[b] = static_cast<std::uint8_t>(payload >> (8 * b));
  }
  return PdoStatus::kOk;
}

PdoStatus decode_pdo(const PdoMapping& mapping, const CanFrame& frame,
                     std::span<std::int64_t> values) {
  if (frame.rtr) return PdoStatus::kRemoteFrame;
  if (values.size() != mapping.size()) return PdoStatus::kWrongValueCount;
  if (frame.len < mapping.byte_length()) return PdoStatus::kFrameTooShort;
  if (frame.len > mapping.byte_length()) return PdoStatus::kFrameTooLong;
  std::uint64_t payload = 0;
  for (std::size_t b = 0; b < frame.len; ++b) {
    payload |= std::uint64_t{frame.data[b]} << (8 * b);
  }
  for (std::size_t i = 0; i < mapping.size(); ++i) {
    const PdoEntry& e = mapping.entry(i);
    std::uint64_t raw = (payload >> mapping.bit_offset(i)) & mask_of(e.bit_length);
    if (e.is_signed && (raw >> (e.bit_length - 1)) & 1u) raw |= ~mask_of(e.bit_length);
    values[i] = static_cast<std::int64_t>(raw);
  }
  return PdoStatus::kOk;
}

}  // namespace antisway::drivers::canopen
