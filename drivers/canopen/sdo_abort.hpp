#pragma once
// SDO abort codes (CiA 301 table 22) and their texts.

#include <cstdint>

namespace antisway::drivers::canopen {

namespace sdo_abort {
inline constexpr std::uint32_t kToggleBitNotAlternated = 0x05030000;
inline constexpr std::uint32_t kTimedOut = 0x05040000;
inline constexpr std::uint32_t kCommandSpecifierInvalid = 0x05040001;
inline constexpr std::uint32_t kInvalidBlockSize = 0x05040002;
inline constexpr std::uint32_t kInvalidSequenceNumber = 0x05040003;
inline constexpr std::uint32_t kCrcError = 0x05040004;
inline constexpr std::uint32_t kOutOfMemory = 0x05040005;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kReadOfWriteOnly = 0x06010001;
inline constexpr std::uint32_t kWriteOfReadOnly = 0x06010002;
inline constexpr std::uint32_t kObjectDoesNotExist = 0x06020000;
inline constexpr std::uint32_t kCannotBeMapped = 0x06040041;
inline constexpr std::uint32_t kPdoLengthExceeded = 0x06040042;
inline constexpr std::uint32_t kParameterIncompatibility = 0x06040043;
inline constexpr std::uint32_t kInternalIncompatibility = 0x06040047;
inline constexpr std::uint32_t kHardwareError = 0x06060000;
inline constexpr std::uint32_t kLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kLengthTooLow = 0x06070013;
inline constexpr std::uint32_t kSubIndexDoesNotExist = 0x06090011;
inline constexpr std::uint32_t kInvalidValue = 0x06090030;
inline constexpr std::uint32_t kValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kValueTooLow = 0x06090032;
inline constexpr std::uint32_t kMaxLessThanMin = 0x06090036;
inline constexpr std::uint32_t kResourceNotAvailable = 0x060A0023;
inline constexpr std::uint32_t kGeneralError = 0x08000000;
inline constexpr std::uint32_t kCannotStore = 0x08000020;
inline constexpr std::uint32_t kCannotStoreLocalControl = 0x08000021;
inline constexpr std::uint32_t kCannotStoreDeviceState = 0x08000022;
inline constexpr std::uint32_t kNoObjectDictionary = 0x08000023;
inline constexpr std::uint32_t kNoDataAvailable = 0x08000024;
}  // namespace sdo_abort

// The CiA 301 text; "unknown SDO abort code" for codes outside the table. Never null.
const char* sdo_abort_text(std::uint32_t abort_code);

}  // namespace antisway::drivers::canopen
