#include "drivers/canopen/emcy.hpp"

#include <cstdio>

namespace antisway::drivers::canopen {

EmcyDecodeResult decode_emcy(const CanFrame& frame) {
  if (frame.extended || frame.rtr || frame.id < 0x081 || frame.id > 0x0FF) {
    return {EmcyDecodeStatus::kNotEmcy, {}, "not an EMCY COB-ID (0x081..0x0FF)"};
  }
  if (frame.len != 8) {
    return {EmcyDecodeStatus::kWrongLength, {}, "EMCY must have 8 data bytes"};
  }
  Emcy e;
  e.node = static_cast<NodeId>(frame.id - 0x080);
  e.error_code = static_cast<std::uint16_t>(frame.data[0] | (frame.data[1] << 8));
  e.error_register = frame.data[2];
  for (std::size_t i = 0; i < 5; ++i) e.vendor[i] = frame.data[3 + i];
  e.timestamp_ns = frame.timestamp_ns;
  return {EmcyDecodeStatus::kOk, e, ""};
}

CanFrame emcy_frame(NodeId node, std::uint16_t error_code, std::uint8_t error_register,
                    const std::array<std::uint8_t, 5>& vendor) {
  CanFrame f;
  f.id = emcy_cob_id(node);
  f.len = 8;
  f.data[0] = static_cast<std::uint8_t>(error_code & 0xFF);
  f.data[1] = static_cast<std::uint8_t>(error_code >> 8);
  f.data[2] = error_register;
  for (std::size_t i = 0; i < 5; ++i) f.data[3 + i] = vendor[i];
  return f;
}

namespace {

struct CodeText {
  std::uint16_t code;
  const char* text;
};

// CiA 301 table 21 and the drive codes of CiA 402-2 (IEC 61800-7-201) met most often.
constexpr CodeText kExact[] = {
    {0x0000, "error reset or no error"},
    {0x1000, "generic error"},
    {0x2310, "continuous over current"},
    {0x2320, "short circuit / earth leakage"},
    {0x3210, "DC link over-voltage"},
    {0x3220, "DC link under-voltage"},
    {0x4210, "excess temperature device"},
    {0x4310, "excess temperature drive"},
    {0x5000, "device hardware"},
    {0x6000, "device software"},
    {0x7121, "motor blocked"},
    {0x7300, "sensor"},
    {0x7305, "incremental sensor 1 fault"},
    {0x8110, "CAN overrun (objects lost)"},
    {0x8120, "CAN in error passive mode"},
    {0x8130, "life guard error or heartbeat error"},
    {0x8140, "recovered from bus off"},
    {0x8150, "CAN-ID collision"},
    {0x8210, "PDO not processed due to length error"},
    {0x8220, "PDO length exceeded"},
    {0x8230, "DAM MPDO not processed, destination object not available"},
    {0x8240, "unexpected SYNC data length"},
    {0x8250, "RPDO timeout"},
    {0x8311, "excess torque"},
    {0x8611, "following error"},
    {0x9000, "external error"},
    {0xF000, "additional functions"},
};

// By high byte (sub-classes), then by high nibble (classes).
constexpr CodeText kByHighByte[] = {
    {0x21, "current, device input side"},
    {0x22, "current inside the device"},
    {0x23, "current, device output side"},
    {0x31, "mains voltage"},
    {0x32, "voltage inside the device"},
    {0x33, "output voltage"},
    {0x41, "ambient temperature"},
    {0x42, "device temperature"},
    {0x61, "internal software"},
    {0x62, "user software"},
    {0x63, "data set"},
    {0x81, "communication"},
    {0x82, "protocol error"},
    {0xFF, "device specific"},
};

constexpr CodeText kByNibble[] = {
    {0x1, "generic error"},        {0x2, "current"},         {0x3, "voltage"},
    {0x4, "temperature"},          {0x5, "device hardware"}, {0x6, "device software"},
    {0x7, "additional modules"},   {0x8, "monitoring"},      {0x9, "external error"},
    {0xF, "additional functions"},
};

}  // namespace

const char* emcy_error_code_text(std::uint16_t error_code) {
  for (const CodeText& c : kExact) {
    if (c.code == error_code) return c.text;
  }
  for (const CodeText& c : kByHighByte) {
    if (c.code == (error_code >> 8)) return c.text;
  }
  for (const CodeText& c : kByNibble) {
    if (c.code == (error_code >> 12)) return c.text;
  }
  return "unknown error code";
}

std::string error_register_text(std::uint8_t reg) {
  static constexpr const char* kBits[8] = {"generic",     "current",       "voltage",
                                           "temperature", "communication", "device profile",
                                           "reserved",    "manufacturer"};
  std::string s;
  for (int bit = 0; bit < 8; ++bit) {
    if (reg & (1u << bit)) {
      if (!s.empty()) s += ", ";
      s += kBits[bit];
    }
  }
  return s.empty() ? "none" : s;
}

std::string describe(const Emcy& e) {
  char head[96];
  std::snprintf(head, sizeof(head), "node %u EMCY 0x%04X (", static_cast<unsigned>(e.node),
                static_cast<unsigned>(e.error_code));
  char reg[32];
  std::snprintf(reg, sizeof(reg), "), register 0x%02X (", static_cast<unsigned>(e.error_register));
  char vendor[40];
  std::snprintf(vendor, sizeof(vendor), "), vendor %02X %02X %02X %02X %02X", e.vendor[0],
                e.vendor[1], e.vendor[2], e.vendor[3], e.vendor[4]);
  return std::string(head) + emcy_error_code_text(e.error_code) + reg +
         error_register_text(e.error_register) + vendor;
}

}  // namespace antisway::drivers::canopen
