#pragma once
// Shared by the fuzz targets: reading bytes off the fuzzer's input without running past its end,
// and a check that aborts (so libFuzzer saves the input) with the broken invariant named.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "drivers/can/can_frame.hpp"

namespace antisway::fuzz {

[[noreturn]] inline void invariant_failed(const char* what, const char* file, int line) {
  std::fprintf(stderr, "fuzz invariant broken at %s:%d: %s\n", file, line, what);
  std::abort();
}

#define FUZZ_CHECK(condition) \
  ((condition) ? (void)0 : ::antisway::fuzz::invariant_failed(#condition, __FILE__, __LINE__))

// Bytes past the end read as zero, so every input is a valid script.
class InputReader {
 public:
  InputReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool empty() const { return pos_ >= size_; }
  std::size_t remaining() const { return empty() ? 0 : size_ - pos_; }
  std::uint8_t u8() { return empty() ? 0 : data_[pos_++]; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  std::uint32_t u32() { return std::uint32_t{u16()} | (std::uint32_t{u16()} << 16); }

  // A frame: 2 bytes id (bits 0..10 the 11-bit id, bit 11 RTR, bit 12 extended: then a third
  // byte extends the id to 19 bits), 1 byte DLC (low nibble; 9..15 mean 8 as in classical CAN),
  // then the DLC's data bytes.
  drivers::CanFrame frame(std::uint64_t timestamp_ns) {
    drivers::CanFrame f;
    const std::uint16_t head = u16();
    f.id = head & 0x7FFu;
    f.rtr = head & 0x800u;
    f.extended = head & 0x1000u;
    if (f.extended) f.id |= std::uint32_t{u8()} << 11;
    const unsigned dlc = u8() & 0x0Fu;
    f.len = static_cast<std::uint8_t>(dlc > 8 ? 8 : dlc);
    for (std::size_t i = 0; i < f.len; ++i) f.data[i] = u8();
    f.timestamp_ns = timestamp_ns;
    return f;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace antisway::fuzz
