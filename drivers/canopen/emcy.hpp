#pragma once
// Emergency messages (CiA 301 7.2.7): COB-ID 0x080 + node, 8 bytes: error code (16 bit, little
// endian), error register (object 0x1001), 5 manufacturer-specific bytes. Error code 0x0000
// means "error reset / no error".

#include <array>
#include <cstdint>
#include <string>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"

namespace antisway::drivers::canopen {

struct Emcy {
  NodeId node = 0;
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> vendor{};
  std::uint64_t timestamp_ns = 0;

  bool is_error_reset() const { return error_code == 0; }
};

enum class EmcyDecodeStatus { kOk, kNotEmcy, kWrongLength };

struct EmcyDecodeResult {
  EmcyDecodeStatus status;
  Emcy emcy;           // valid when status == kOk
  const char* reason;  // why not, for logs
};

// kNotEmcy for frames outside 0x081..0x0FF (SYNC 0x080 included), kWrongLength for DLC != 8.
EmcyDecodeResult decode_emcy(const CanFrame& frame);

CanFrame emcy_frame(NodeId node, std::uint16_t error_code, std::uint8_t error_register,
                    const std::array<std::uint8_t, 5>& vendor = {});

// Text for an error code: the exact meaning for common CiA 301 / CiA 402 codes, otherwise the
// class from its high byte or nibble (e.g. 0x3xxx "voltage"). Never null.
const char* emcy_error_code_text(std::uint16_t error_code);

// Bits of the error register (object 0x1001).
std::string error_register_text(std::uint8_t error_register);

// "node 1 EMCY 0x2310 (continuous over current), register 0x03 (generic, current), vendor 01 02
// 03 04 05"
std::string describe(const Emcy& emcy);

}  // namespace antisway::drivers::canopen
