#pragma once
// Blocking SDO transfers for commissioning (not for the real-time loop): start a transfer on an
// SdoClient and pump its CanBus until the transfer ends. The client's response timeout ends a
// silent transfer; `total_timeout` bounds a transfer that keeps going.

#include <chrono>
#include <cstdint>
#include <cstring>
#include <functional>
#include <span>
#include <type_traits>
#include <vector>

#include "drivers/canopen/sdo_client.hpp"

namespace antisway::drivers::canopen {

struct BlockingSdoOptions {
  std::chrono::nanoseconds total_timeout = std::chrono::seconds(10);
  // Called between polls of the bus when no frame is waiting; default: sleep 100 µs. Tests use it
  // to run a scripted server in the same thread.
  std::function<void()> idle;
  // Receives every frame that is not for this SDO client (boot-ups, heartbeats, ...), which would
  // otherwise be consumed and dropped while pumping.
  std::function<void(const CanFrame&)> other_frames;
};

SdoResult sdo_download(SdoClient& client, std::uint16_t index, std::uint8_t subindex,
                       std::span<const std::uint8_t> data, const BlockingSdoOptions& options = {});
// On success `out` holds the uploaded bytes.
SdoResult sdo_upload(SdoClient& client, std::uint16_t index, std::uint8_t subindex,
                     std::vector<std::uint8_t>& out, const BlockingSdoOptions& options = {});

// Integer objects, little-endian, of exactly sizeof(T) bytes.
template <typename T>
requires std::is_integral_v<T> SdoResult
sdo_download_value(SdoClient& client, std::uint16_t index, std::uint8_t subindex, T value,
                   const BlockingSdoOptions& options = {}) {
  std::uint8_t bytes[sizeof(T)];
  using U = std::make_unsigned_t<T>;
  const U u = static_cast<U>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i) bytes[i] = static_cast<std::uint8_t>(u >> (8 * i));
  return sdo_download(client, index, subindex, bytes, options);
}

// A success whose size is not sizeof(T) turns into kProtocolError with abort code 0x06070010
// (no abort is sent: the transfer itself was complete).
template <typename T>
requires std::is_integral_v<T> SdoResult sdo_upload_value(SdoClient& client, std::uint16_t index,
                                                          std::uint8_t subindex, T& value,
                                                          const BlockingSdoOptions& options = {}) {
  std::vector<std::uint8_t> bytes;
  SdoResult r = sdo_upload(client, index, subindex, bytes, options);
  if (!r.ok()) return r;
  if (bytes.size() != sizeof(T)) {
    r.outcome = SdoOutcome::kProtocolError;
    r.abort_code = sdo_abort::kLengthMismatch;
    r.reason = "uploaded size differs from the expected type's size";
    return r;
  }
  using U = std::make_unsigned_t<T>;
  U u = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) u |= static_cast<U>(U{bytes[i]} << (8 * i));
  value = static_cast<T>(u);
  return r;
}

}  // namespace antisway::drivers::canopen
