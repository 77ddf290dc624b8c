// Fuzz target: crane-sim's SDO server fed arbitrary requests, twice over:
//  - a bare SdoServer on a dictionary with every data type, access type and value check, where
//    the answers are checked against CiA 301 7.2.4.3 (one response per request, none for an
//    abort or a frame that is not a request, the multiplexer echoed, a valid server command
//    specifier, abort codes from the table) and the dictionary's values never leave their range,
//    and read-only objects never change;
//  - a whole simulated CiA 402 drive (Drive402) given the same frames on its request COB-ID plus
//    NMT commands, SYNCs and arbitrary other frames, so that SDO writes to its PDO communication
//    and mapping objects rebuild PDO channels that then run.
// Input: 1 byte server buffer capacity, then steps of 1 op byte + frame bytes.

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/object_dictionary.hpp"
#include "drivers/canopen/sdo_abort.hpp"
#include "drivers/canopen/sdo_server.hpp"
#include "tests/fuzz/fuzz_input.hpp"
#include "tools/crane_sim/drive_402.hpp"

namespace {

using namespace antisway::crane_sim;
using antisway::drivers::CanFrame;
using antisway::drivers::canopen::SdoServer;
namespace co = antisway::drivers::canopen;

constexpr co::NodeId kNode = 9;

struct Object {
  std::uint16_t index;
  std::uint8_t subindex;
};
constexpr std::array<Object, 12> kObjects{{{0x2000, 0},
                                           {0x2001, 0},
                                           {0x2002, 0},
                                           {0x2003, 0},
                                           {0x2004, 0},
                                           {0x2005, 0},
                                           {0x2006, 0},
                                           {0x2007, 0},
                                           {0x2008, 0},
                                           {0x2009, 1},
                                           {0x2009, 2},
                                           {0x1000, 0}}};

void build_dictionary(ObjectDictionary& od) {
  od.add(0x1000, 0, OdType::kUnsigned32, OdAccess::kConst, 0x00020192, "device type");
  od.add(0x2000, 0, OdType::kUnsigned8, OdAccess::kRw, 7, "u8");
  auto& ranged = od.add(0x2001, 0, OdType::kInteger16, OdAccess::kRw, 0, "ranged i16");
  ranged.min = -100;
  ranged.max = 100;
  od.add(0x2002, 0, OdType::kUnsigned32, OdAccess::kRw, 1, "choice u32").allowed = {1, 2, 3};
  od.add(0x2003, 0, OdType::kInteger32, OdAccess::kRo, 42, "ro i32");
  od.add(0x2004, 0, OdType::kUnsigned16, OdAccess::kWo, 0, "wo u16");
  od.add_string(0x2005, 0, OdAccess::kRw, "hello", "rw string", 20);
  od.add_string(0x2006, 0, OdAccess::kConst, "a device name longer than one segment", "name");
  od.add(0x2007, 0, OdType::kBoolean, OdAccess::kRw, 0, "bool");
  od.add(0x2008, 0, OdType::kInteger8, OdAccess::kConst, -5, "const i8");
  od.add(0x2009, 0, OdType::kUnsigned8, OdAccess::kConst, 2, "count");
  od.add(0x2009, 1, OdType::kUnsigned32, OdAccess::kRw, 0, "u32 a");
  od.add(0x2009, 2, OdType::kInteger32, OdAccess::kRw, -1, "i32 b");
  // A validator like the devices': refuses one value with a device-specific code.
  od.set_write_validator([](const OdEntry& e, std::int64_t value) -> std::uint32_t {
    return e.index == 0x2009 && value == 13 ? co::sdo_abort::kParameterIncompatibility : 0;
  });
}

void check_dictionary(const ObjectDictionary& od) {
  for (const Object& o : kObjects) {
    const OdEntry* e = od.find(o.index, o.subindex);
    FUZZ_CHECK(e != nullptr);
    if (e->type == OdType::kVisibleString) {
      if (e->writable()) FUZZ_CHECK(e->text.size() <= e->text_capacity);
      continue;
    }
    FUZZ_CHECK(e->value >= od_type_min(e->type) && e->value <= od_type_max(e->type));
    if (e->min) FUZZ_CHECK(e->value >= *e->min);
    if (e->max) FUZZ_CHECK(e->value <= *e->max);
    if (!e->allowed.empty()) {
      FUZZ_CHECK(std::find(e->allowed.begin(), e->allowed.end(), e->value) != e->allowed.end());
    }
    if (e->index == 0x2009 && e->subindex != 0) FUZZ_CHECK(e->value != 13);
  }
  FUZZ_CHECK(od.find(0x2003, 0)->value == 42 && od.find(0x2008, 0)->value == -5);
  FUZZ_CHECK(od.find(0x1000, 0)->value == 0x00020192);
  FUZZ_CHECK(od.find(0x2006, 0)->text == "a device name longer than one segment");
}

void check_response(const CanFrame& req, bool answered, const CanFrame& resp) {
  const unsigned ccs = req.data[0] >> 5;
  const bool is_request = req.len == 8 && !req.rtr;
  FUZZ_CHECK(answered == (is_request && ccs != 4));
  if (!answered) return;
  FUZZ_CHECK(resp.id == co::sdo_response_cob_id(kNode) && resp.len == 8 && !resp.rtr &&
             !resp.extended);
  const unsigned scs = resp.data[0] >> 5;
  FUZZ_CHECK(scs <= 4);
  if (scs == 4) {
    const std::uint32_t code = resp.data[4] | resp.data[5] << 8 | resp.data[6] << 16 |
                               static_cast<std::uint32_t>(resp.data[7]) << 24;
    FUZZ_CHECK(code != 0);
    FUZZ_CHECK(std::strcmp(co::sdo_abort_text(code), co::sdo_abort_text(0xFFFFFFFF)) != 0);
    if (ccs >= 5) FUZZ_CHECK(code == co::sdo_abort::kCommandSpecifierInvalid);
    return;
  }
  // Each request is answered by its own kind of response (CiA 301 figures 30-35).
  constexpr unsigned kExpectedScs[4] = {1, 3, 2, 0};  // ccs 0..3 -> scs
  FUZZ_CHECK(scs == kExpectedScs[ccs]);
  if (ccs == 1 || ccs == 2) {
    FUZZ_CHECK(std::memcmp(&req.data[1], &resp.data[1], 3) == 0);  // multiplexer echoed
  }
  if (ccs == 0 || ccs == 3) {
    FUZZ_CHECK((resp.data[0] & 0x10) == (req.data[0] & 0x10));  // toggle echoed
  }
}

// Counts what the simulated drive sends; SDO responses on its COB-ID must be 8 bytes.
class CheckingBus final : public antisway::drivers::CanBus {
 public:
  antisway::drivers::SendResult send(const CanFrame& frame) override {
    FUZZ_CHECK(frame.len <= 8);
    if (frame.id == co::sdo_response_cob_id(1)) FUZZ_CHECK(frame.len == 8);
    ++sent;
    return antisway::drivers::SendResult::kSent;
  }
  bool receive(CanFrame&) override { return false; }
  antisway::drivers::BusState state() const override {
    return antisway::drivers::BusState::kErrorActive;
  }
  antisway::drivers::BusCounters counters() const override { return {}; }
  std::uint64_t sent = 0;
};

CanFrame request_frame(antisway::fuzz::InputReader& in, std::uint8_t op) {
  CanFrame f;
  f.len = (op & 0x02) ? static_cast<std::uint8_t>(in.u8() % 9) : 8;
  f.rtr = (op & 0x06) == 0x06;
  for (auto& b : f.data) b = in.u8();
  if (op & 0x08) {  // address a known object, so the fuzzer reaches the checks past existence
    const Object& o = kObjects[f.data[1] % kObjects.size()];
    f.data[1] = static_cast<std::uint8_t>(o.index);
    f.data[2] = static_cast<std::uint8_t>(o.index >> 8);
    f.data[3] = o.subindex;
  }
  return f;
}

}  // namespace

// The simulated drive logs its state changes (spdlog info) on every input: millions of lines, a
// log of hundreds of MB per ten minutes and a slower search. Warnings and errors still show.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::warn);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  antisway::fuzz::InputReader in(data, size);
  ObjectDictionary od;
  build_dictionary(od);
  SdoServer server(od, kNode, 1 + in.u8() % 64);

  CheckingBus bus;
  Drive402 drive(bus, DriveSettings{}, NodeIdentity{}, NodeCommSettings{});
  std::uint64_t now_ns = 1'000'000;
  drive.power_on(now_ns);

  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    if (!(op & 0x01)) {
      CanFrame req = request_frame(in, op);
      req.id = co::sdo_request_cob_id(kNode);
      CanFrame resp;
      const bool answered = server.on_request(req, resp);
      check_response(req, answered, resp);
      check_dictionary(od);
      if (op & 0x80) server.reset();
      continue;
    }
    now_ns += 1'000'000;
    switch ((op >> 4) & 0x03) {
      case 0: {  // an SDO request to the drive
        CanFrame req = request_frame(in, op);
        req.id = co::sdo_request_cob_id(drive.id());
        drive.on_frame(req, now_ns);
        break;
      }
      case 1: {  // NMT: start / stop / pre-operational / resets, to the drive or all
        CanFrame nmt;
        nmt.len = 2;
        constexpr std::uint8_t kCommands[] = {0x01, 0x02, 0x80, 0x81, 0x82};
        nmt.data[0] = kCommands[in.u8() % 5];
        nmt.data[1] = (op & 0x40) ? 0 : drive.id();
        drive.on_frame(nmt, now_ns);
        break;
      }
      case 2:  // any frame (RPDOs once operational)
        drive.on_frame(in.frame(now_ns), now_ns);
        break;
      default:  // a SYNC: RPDO data takes effect, TPDOs go out
        drive.on_sync();
        drive.transmit_sync_pdos();
        break;
    }
    drive.poll(now_ns);
  }
  return 0;
}
