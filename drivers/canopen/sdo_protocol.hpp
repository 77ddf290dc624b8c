#pragma once
// The SDO protocol's frame layout (CiA 301 7.2.4.3), shared by the client (sdo_client) and the
// server (sdo_server) so that both sides encode and decode one set of bits. All SDO frames are
// 8 bytes:
//   byte 0     command: bits 7..5 the command specifier (ccs from the client, scs from the
//              server), the rest as below
//   bytes 1..3 multiplexer: index (little-endian), sub-index (initiate and abort frames)
//   bytes 4..7 expedited data, the indicated size (u32) or the abort code (u32)
// Initiate download request / initiate upload response: bit 1 e (expedited), bit 0 s (size
// indicated), bits 3..2 n (expedited: bytes of 4..7 without data). Segments (download request,
// upload response): bit 4 t (toggle), bits 3..1 n (bytes of 1..7 without data), bit 0 c (last).
// Segment acknowledges (download response, upload request): bit 4 t. Abort: scs/ccs 4 (0x80).

#include <cstddef>
#include <cstdint>

#include "drivers/can/can_frame.hpp"

namespace antisway::drivers::canopen::sdo {

// Client command specifiers.
namespace ccs {
inline constexpr std::uint8_t kDownloadSegment = 0;
inline constexpr std::uint8_t kInitiateDownload = 1;
inline constexpr std::uint8_t kInitiateUpload = 2;
inline constexpr std::uint8_t kUploadSegment = 3;
inline constexpr std::uint8_t kAbort = 4;
inline constexpr std::uint8_t kBlockUpload = 5;
inline constexpr std::uint8_t kBlockDownload = 6;
}  // namespace ccs

// Server command specifiers.
namespace scs {
inline constexpr std::uint8_t kUploadSegment = 0;
inline constexpr std::uint8_t kDownloadSegment = 1;
inline constexpr std::uint8_t kInitiateUpload = 2;
inline constexpr std::uint8_t kInitiateDownload = 3;
inline constexpr std::uint8_t kAbort = 4;
}  // namespace scs

inline constexpr std::size_t kFrameBytes = 8;
inline constexpr std::size_t kExpeditedOffset = 4;  // expedited data, size or abort code
inline constexpr std::size_t kMaxExpeditedBytes = 4;
inline constexpr std::size_t kSegmentOffset = 1;
inline constexpr std::size_t kSegmentBytes = 7;

inline constexpr std::uint8_t kExpeditedBit = 0x02;
inline constexpr std::uint8_t kSizeIndicatedBit = 0x01;
inline constexpr std::uint8_t kToggleBit = 0x10;
inline constexpr std::uint8_t kLastSegmentBit = 0x01;

constexpr std::uint8_t command_specifier(std::uint8_t byte0) { return byte0 >> 5; }
constexpr bool expedited(std::uint8_t byte0) { return (byte0 & kExpeditedBit) != 0; }
constexpr bool size_indicated(std::uint8_t byte0) { return (byte0 & kSizeIndicatedBit) != 0; }
constexpr bool toggle(std::uint8_t byte0) { return (byte0 & kToggleBit) != 0; }
constexpr bool last_segment(std::uint8_t byte0) { return (byte0 & kLastSegmentBit) != 0; }

// Expedited initiate (download request or upload response, `cs` 1 or 2) of 1..4 bytes, size
// indicated.
constexpr std::uint8_t expedited_initiate(std::uint8_t cs, std::size_t bytes) {
  return static_cast<std::uint8_t>(cs << 5 | (kMaxExpeditedBytes - bytes) << 2 | kExpeditedBit |
                                   kSizeIndicatedBit);
}
// Segmented initiate, the size (u32) in bytes 4..7.
constexpr std::uint8_t segmented_initiate(std::uint8_t cs) {
  return static_cast<std::uint8_t>(cs << 5 | kSizeIndicatedBit);
}
// Data bytes of an expedited initiate; without a size indication all four count (CiA 301:
// "unspecified number of bytes", the receiver decides).
constexpr std::size_t expedited_bytes(std::uint8_t byte0) {
  return size_indicated(byte0) ? kMaxExpeditedBytes - ((byte0 >> 2) & 0x03) : kMaxExpeditedBytes;
}

// A segment (download request ccs 0, upload response scs 0) carrying 0..7 bytes.
constexpr std::uint8_t segment(std::uint8_t cs, bool toggle_bit, std::size_t bytes, bool last) {
  return static_cast<std::uint8_t>(cs << 5 | (toggle_bit ? kToggleBit : 0) |
                                   (kSegmentBytes - bytes) << 1 | (last ? kLastSegmentBit : 0));
}
constexpr std::size_t segment_bytes(std::uint8_t byte0) {
  return kSegmentBytes - ((byte0 >> 1) & 0x07);
}
// A segment's acknowledge or request (download response scs 1, upload request ccs 3).
constexpr std::uint8_t segment_ack(std::uint8_t cs, bool toggle_bit) {
  return static_cast<std::uint8_t>(cs << 5 | (toggle_bit ? kToggleBit : 0));
}

inline void put_u32(CanFrame& f, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) f.data[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint32_t get_u32(const CanFrame& f, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= std::uint32_t{f.data[at + i]} << (8 * i);
  return v;
}

inline void put_multiplexer(CanFrame& f, std::uint16_t index, std::uint8_t subindex) {
  f.data[1] = static_cast<std::uint8_t>(index & 0xFF);
  f.data[2] = static_cast<std::uint8_t>(index >> 8);
  f.data[3] = subindex;
}
inline std::uint16_t index_of(const CanFrame& f) {
  return static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
}
inline std::uint8_t subindex_of(const CanFrame& f) { return f.data[3]; }

// An 8-byte SDO frame on `cob_id` with command byte `byte0`, the rest zero.
inline CanFrame frame(std::uint32_t cob_id, std::uint8_t byte0) {
  CanFrame f;
  f.id = cob_id;
  f.len = kFrameBytes;
  f.data[0] = byte0;
  return f;
}

// Abort transfer (either side): 0x80, the multiplexer, the abort code.
inline CanFrame abort_frame(std::uint32_t cob_id, std::uint16_t index, std::uint8_t subindex,
                            std::uint32_t abort_code) {
  CanFrame f = frame(cob_id, static_cast<std::uint8_t>(ccs::kAbort << 5));
  put_multiplexer(f, index, subindex);
  put_u32(f, kExpeditedOffset, abort_code);
  return f;
}

}  // namespace antisway::drivers::canopen::sdo
