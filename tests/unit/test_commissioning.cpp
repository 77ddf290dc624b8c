// SDO commissioning against a scripted SDO server on the in-process bus: the exact sequence of
// requests (written out literally from CiA 301 / CiA 402), some request frames byte by byte, and
// the failure messages for an abort, a wrong identity, a mode that does not take and a silence.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "drivers/can/inproc_bus.hpp"
#include "drivers/devices/commissioning.hpp"

namespace antisway::drivers {
namespace {

struct Request {
  char op;  // 'R' upload, 'W' download, 'N' NMT command (index = command, sub = node)
  std::uint16_t index;
  std::uint8_t sub;
  std::uint32_t value = 0;
  std::uint8_t size = 0;
  bool operator==(const Request&) const = default;
};

std::ostream& operator<<(std::ostream& os, const Request& r) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%c %04X:%02X = 0x%08X (%u bytes)", r.op, r.index, r.sub, r.value,
                r.size);
  return os << buf;
}

Request R(std::uint16_t i, std::uint8_t s) { return {'R', i, s, 0, 0}; }
Request W(std::uint16_t i, std::uint8_t s, std::uint32_t v, std::uint8_t size) {
  return {'W', i, s, v, size};
}
Request N(std::uint8_t command, std::uint8_t node) { return {'N', command, node, 0, 0}; }

// Answers expedited SDO requests for one node from a table, from inside the bus observer, so the
// master's blocking transfers complete without threads or sleeps.
class ScriptedSdoServer {
 public:
  ScriptedSdoServer(InprocBus& bus, canopen::NodeId node)
      : endpoint_(bus.attach("server")), node_(node) {
    const CanFilter none[] = {CanFilter::exact(0x7FF)};  // it never reads its own queue
    endpoint_->set_filters(none);
    bus.set_observer([this](const CanFrame& f, const std::string& sender) {
      if (sender != "server") on_frame(f);
    });
  }

  void set(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    od_[{index, sub}] = {value, size};
  }
  void abort_on(std::uint16_t index, std::uint8_t sub, std::uint32_t code) {
    aborts_[{index, sub}] = code;
  }
  // Writes are confirmed but the object keeps at most `max`.
  void clamp_on(std::uint16_t index, std::uint8_t sub, std::uint32_t max) {
    clamps_[{index, sub}] = max;
  }
  bool mode_follows_write = true;  // a write of 0x6060 shows in 0x6061

  std::vector<Request> log;
  std::vector<CanFrame> requests;  // raw SDO request frames

 private:
  void respond(std::initializer_list<std::uint8_t> bytes) {
    CanFrame r;
    r.id = 0x580u + node_;
    r.len = 8;
    std::size_t i = 0;
    for (std::uint8_t b : bytes) r.data[i++] = b;
    endpoint_->send(r);
  }

  void on_frame(const CanFrame& f) {
    if (f.id == 0 && f.len == 2) {
      log.push_back(N(f.data[0], f.data[1]));
      return;
    }
    if (f.id != 0x600u + node_ || f.len != 8) return;
    requests.push_back(f);
    const std::uint8_t cmd = f.data[0];
    const std::uint16_t index = static_cast<std::uint16_t>(f.data[1] | f.data[2] << 8);
    const std::uint8_t sub = f.data[3];
    const auto key = std::make_pair(index, sub);
    const std::uint8_t i_lo = f.data[1], i_hi = f.data[2];
    if ((cmd >> 5) == 1) {  // initiate download, expedited with size (CiA 301 7.2.4.3.3)
      const std::uint8_t size = static_cast<std::uint8_t>(4 - ((cmd >> 2) & 3));
      std::uint32_t v = 0;
      for (int b = 0; b < size; ++b) v |= std::uint32_t{f.data[4 + b]} << (8 * b);
      log.push_back(W(index, sub, v, size));
      if (auto a = aborts_.find(key); a != aborts_.end()) return send_abort(f, a->second);
      if (auto c = clamps_.find(key); c != clamps_.end()) v = std::min(v, c->second);
      od_[key] = {v, size};
      if (index == 0x6060 && mode_follows_write) od_[{0x6061, 0}] = {v, 1};
      respond({0x60, i_lo, i_hi, sub, 0, 0, 0, 0});
    } else if ((cmd >> 5) == 2) {  // initiate upload
      log.push_back(R(index, sub));
      if (auto a = aborts_.find(key); a != aborts_.end()) return send_abort(f, a->second);
      auto it = od_.find(key);
      if (it == od_.end()) return send_abort(f, 0x06020000);
      const auto [v, size] = it->second;
      respond({static_cast<std::uint8_t>(0x43 | (4 - size) << 2), i_lo, i_hi, sub,
               static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
               static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
    }
  }

  void send_abort(const CanFrame& f, std::uint32_t code) {
    respond({0x80, f.data[1], f.data[2], f.data[3], static_cast<std::uint8_t>(code),
             static_cast<std::uint8_t>(code >> 8), static_cast<std::uint8_t>(code >> 16),
             static_cast<std::uint8_t>(code >> 24)});
  }

  std::unique_ptr<InprocBus::Endpoint> endpoint_;
  canopen::NodeId node_;
  std::map<std::pair<std::uint16_t, std::uint8_t>, std::pair<std::uint32_t, std::uint8_t>> od_;
  std::map<std::pair<std::uint16_t, std::uint8_t>, std::uint32_t> aborts_;
  std::map<std::pair<std::uint16_t, std::uint8_t>, std::uint32_t> clamps_;
};

NodeCommissioning drive_plan() {
  Cia402DriveConfig drive;
  drive.node = 1;
  drive.mode = cia402::Mode::kCyclicSynchronousTorque;
  NodeCommissioning p;
  p.name = "drive";
  p.node = 1;
  p.identity = IdentityCheck{0x0000009A, 0x00030924, std::nullopt};
  p.reads = {{0x6076, 0, 4, "rated torque"}};
  p.pdos = cia402_pdos(drive);
  p.heartbeat_producer_ms = 100;
  p.heartbeat_consumers = {{127, 300}};  // the master, node 127, 300 ms
  p.mode_of_operation = 10;
  return p;
}

struct Fixture : ::testing::Test {
  InprocBus bus;
  std::unique_ptr<InprocBus::Endpoint> master = bus.attach("master");
  ScriptedSdoServer server{bus, 1};

  Fixture() {
    server.set(0x1018, 1, 0x0000009A, 4);
    server.set(0x1018, 2, 0x00030924, 4);
    server.set(0x1018, 3, 0x00010002, 4);
    server.set(0x6076, 0, 2000, 4);
    server.set(0x6061, 0, 0, 1);
    server.set(0x6040, 0, 0x0100, 2);  // halt set, as some drives come up
  }
};

TEST_F(Fixture, DriveSequenceIsExactlyTheCiA301Order) {
  const CommissioningReport r = commission_node(*master, drive_plan());
  ASSERT_TRUE(r.ok) << r.error;
  const std::vector<Request> expected{
      N(0x80, 1),  // enter pre-operational
      R(0x1018, 1), R(0x1018, 2), R(0x6076, 0),
      // TPDO1: invalid, synchronous, mapping cleared, statusword + velocity actual, count, valid
      W(0x1800, 1, 0x80000181, 4), W(0x1800, 2, 1, 1), W(0x1A00, 0, 0, 1),
      W(0x1A00, 1, 0x60410010, 4), W(0x1A00, 2, 0x606C0020, 4), W(0x1A00, 0, 2, 1),
      W(0x1800, 1, 0x00000181, 4),
      // TPDO2: position actual + torque actual
      W(0x1801, 1, 0x80000281, 4), W(0x1801, 2, 1, 1), W(0x1A01, 0, 0, 1),
      W(0x1A01, 1, 0x60640020, 4), W(0x1A01, 2, 0x60770010, 4), W(0x1A01, 0, 2, 1),
      W(0x1801, 1, 0x00000281, 4),
      // RPDO1 (CST): controlword + target torque
      W(0x1400, 1, 0x80000201, 4), W(0x1400, 2, 1, 1), W(0x1600, 0, 0, 1),
      W(0x1600, 1, 0x60400010, 4), W(0x1600, 2, 0x60710010, 4), W(0x1600, 0, 2, 1),
      W(0x1400, 1, 0x00000201, 4),
      // Unused PDOs: RPDO2's and TPDO3's communication objects do not exist on this device
      // (the server aborts 0x06020000): each direction's scan ends there.
      R(0x1401, 1), R(0x1802, 1), W(0x1017, 0, 100, 2),  // heartbeat producer 100 ms
      W(0x1016, 1, 0x007F012C, 4),                       // consume node 127 with 300 ms
      R(0x6061, 0),                                      // shows 0: change needed
      R(0x6040, 0),                                      // halt set ...
      W(0x6040, 0, 0x0000, 2),                           // ... cleared before the mode change
      W(0x6060, 0, 10, 1),                               // cyclic synchronous torque
      R(0x6061, 0), N(0x01, 1),                          // start
  };
  EXPECT_EQ(server.log, expected);
  EXPECT_EQ(r.vendor_id, 0x9Au);
  EXPECT_EQ(r.product_code, 0x30924u);
  EXPECT_EQ(r.value(0x6076, 0), 2000u);
  EXPECT_EQ(r.mode_displayed, 10);
  EXPECT_EQ(r.sdo_transfers, 33u);
  EXPECT_TRUE(r.unused_pdos_invalid.empty());
  ASSERT_EQ(r.notes.size(), 2u);
  EXPECT_NE(r.notes[0].find("0x1401:01"), std::string::npos) << r.notes[0];
  EXPECT_NE(r.notes[0].find("no RPDO2"), std::string::npos) << r.notes[0];
  EXPECT_NE(r.notes[1].find("no TPDO3"), std::string::npos) << r.notes[1];
}

TEST_F(Fixture, RequestFramesAreTheCiA301Bytes) {
  ASSERT_TRUE(commission_node(*master, drive_plan()).ok);
  ASSERT_GE(server.requests.size(), 6u);
  auto bytes = [](const CanFrame& f) {
    return std::vector<std::uint8_t>(f.data.begin(), f.data.begin() + f.len);
  };
  using B = std::vector<std::uint8_t>;
  EXPECT_EQ(server.requests[0].id, 0x601u);
  EXPECT_EQ(bytes(server.requests[0]), (B{0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}));  // upload
  EXPECT_EQ(bytes(server.requests[3]), (B{0x23, 0x00, 0x18, 0x01, 0x81, 0x01, 0x00, 0x80}));
  EXPECT_EQ(bytes(server.requests[4]), (B{0x2F, 0x00, 0x18, 0x02, 0x01, 0, 0, 0}));
  EXPECT_EQ(bytes(server.requests[6]), (B{0x23, 0x00, 0x1A, 0x01, 0x10, 0x00, 0x41, 0x60}));
  // Upload of RPDO2's COB-ID (the unused-PDO scan), then the heartbeat producer time.
  EXPECT_EQ(bytes(server.requests[24]), (B{0x40, 0x01, 0x14, 0x01, 0, 0, 0, 0}));
  EXPECT_EQ(bytes(server.requests[26]), (B{0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}));
}

TEST_F(Fixture, DriveAlreadyInModeIsNotAnError) {
  server.set(0x6061, 0, 10, 1);
  const CommissioningReport r = commission_node(*master, drive_plan());
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_GE(server.log.size(), 3u);
  const std::vector<Request> tail(server.log.end() - 3, server.log.end());
  EXPECT_EQ(tail, (std::vector<Request>{W(0x1016, 1, 0x007F012C, 4), R(0x6061, 0), N(0x01, 1)}));
}

TEST_F(Fixture, HaltAlreadyClearIsNotWritten) {
  server.set(0x6040, 0, 0x0000, 2);
  ASSERT_TRUE(commission_node(*master, drive_plan()).ok);
  const std::vector<Request> tail(server.log.end() - 5, server.log.end());
  EXPECT_EQ(tail, (std::vector<Request>{R(0x6061, 0), R(0x6040, 0), W(0x6060, 0, 10, 1),
                                        R(0x6061, 0), N(0x01, 1)}));
}

TEST_F(Fixture, AbortNamesNodeObjectActionAndAbortText) {
  server.abort_on(0x1A00, 2, 0x06040041);
  const CommissioningReport r = commission_node(*master, drive_plan());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error,
            "node 1 (drive): writing TPDO1 mapping entry 2 = 0x606C0020 (object 0x1A00:02): "
            "aborted by the server: 0x06040041 Object cannot be mapped to the PDO.");
  ASSERT_TRUE(r.sdo_failure.has_value());
  EXPECT_EQ(r.sdo_failure->abort_code, 0x06040041u);
  // Nothing after the failed write: the PDO stays invalid, the node is not started.
  EXPECT_EQ(server.log.back(), W(0x1A00, 2, 0x606C0020, 4));
}

TEST_F(Fixture, AbortOnUploadNamesTheRead) {
  server.abort_on(0x6076, 0, 0x06020000);
  const CommissioningReport r = commission_node(*master, drive_plan());
  EXPECT_EQ(r.error,
            "node 1 (drive): reading rated torque (object 0x6076:00): aborted by the server: "
            "0x06020000 Object does not exist in the object dictionary.");
}

TEST_F(Fixture, WrongVendorIdStopsCommissioning) {
  server.set(0x1018, 1, 0x12345678, 4);
  const CommissioningReport r = commission_node(*master, drive_plan());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error,
            "node 1 (drive): checking identity, vendor id (object 0x1018:01): vendor id is "
            "0x12345678, expected 0x0000009A");
  EXPECT_EQ(server.log, (std::vector<Request>{N(0x80, 1), R(0x1018, 1)}));
  EXPECT_EQ(r.vendor_id, 0x12345678u);
}

TEST_F(Fixture, WrongRevisionWhenChecked) {
  NodeCommissioning p = drive_plan();
  p.identity->revision = 0x00010003;
  const CommissioningReport r = commission_node(*master, p);
  EXPECT_EQ(r.error,
            "node 1 (drive): checking identity, revision number (object 0x1018:03): revision "
            "number is 0x00010002, expected 0x00010003");
}

TEST_F(Fixture, ModeThatDoesNotTakeIsReported) {
  server.mode_follows_write = false;
  NodeCommissioning p = drive_plan();
  p.mode_display_attempts = 3;
  const CommissioningReport r = commission_node(*master, p);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error,
            "node 1 (drive): checking the mode of operation display (object 0x6061:00): shows 0 "
            "after 3 reads, expected 10 as written to 0x6060:00");
  const std::vector<Request> tail(server.log.end() - 4, server.log.end());
  EXPECT_EQ(tail,
            (std::vector<Request>{W(0x6060, 0, 10, 1), R(0x6061, 0), R(0x6061, 0), R(0x6061, 0)}));
}

TEST_F(Fixture, DisabledPdoIsOnlyInvalidated) {
  NodeCommissioning p;
  p.name = "inclinometer";
  p.node = 1;
  p.enter_pre_operational = false;
  p.start = false;
  p.pdos = cia410_pdos();
  p.pdos.push_back({PdoDirection::kTpdo, 2, 0, false, 1, {}});
  ASSERT_TRUE(commission_node(*master, p).ok);
  const std::vector<Request> expected{
      W(0x1800, 1, 0x80000181, 4),
      W(0x1800, 2, 1, 1),
      W(0x1A00, 0, 0, 1),
      W(0x1A00, 1, 0x60100010, 4),
      W(0x1A00, 0, 1, 1),
      W(0x1800, 1, 0x181, 4),
      W(0x1801, 1, 0x80000281, 4),
      R(0x1400, 1),  // no RPDO1 on this device: the RPDO scan ends at once
      R(0x1802, 1),  // TPDO1 and 2 are the plan's; TPDO3 does not exist
  };
  EXPECT_EQ(server.log, expected);
}

TEST_F(Fixture, IoModuleMapsDigitalInputs) {
  NodeCommissioning p;
  p.node = 1;
  p.enter_pre_operational = false;
  p.start = false;
  p.pdos = cia401_pdos(0x1C3);  // a configured COB-ID instead of the predefined one
  ASSERT_TRUE(commission_node(*master, p).ok);
  EXPECT_EQ(server.log[0], W(0x1800, 1, 0x800001C3, 4));
  EXPECT_EQ(server.log[3], W(0x1A00, 1, 0x60000108, 4));
}

TEST(Commissioning, SilentNodeTimesOutWithNodeAndObject) {
  InprocBus bus;
  auto master = bus.attach("master");
  NodeCommissioning p;
  p.name = "inclinometer";
  p.node = 5;
  p.reads = {{0x6000, 0, 2, "resolution"}};
  CommissioningOptions o;
  o.sdo_response_timeout = std::chrono::milliseconds(20);
  const CommissioningReport r = commission_node(*master, p, o);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error,
            "node 5 (inclinometer): reading resolution (object 0x6000:00): timed out (no "
            "response from the server): 0x05040000 SDO protocol timed out.");
}

TEST(Commissioning, BadPlansAreRejectedWithAllProblems) {
  InprocBus bus;
  auto master = bus.attach("master");
  NodeCommissioning p;
  p.node = 2;
  p.pdos.push_back({PdoDirection::kTpdo, 0, 0, true, 1, {canopen::PdoEntry::u8(0x6000, 1)}});
  p.pdos.push_back({PdoDirection::kRpdo, 5, 0, true, 1, {canopen::PdoEntry::u8(0x6000, 1)}});
  p.pdos.push_back({PdoDirection::kTpdo,
                    3,
                    0,
                    true,
                    1,
                    {canopen::PdoEntry::u32(0x6000, 1), canopen::PdoEntry::u32(0x6000, 2),
                     canopen::PdoEntry::u8(0x6000, 3)}});
  const std::vector<std::string> issues = check_plan(p);
  ASSERT_EQ(issues.size(), 3u);
  EXPECT_NE(issues[0].find("TPDO0: PDO number must be 1..512"), std::string::npos) << issues[0];
  EXPECT_NE(issues[1].find("RPDO5: no predefined COB-ID"), std::string::npos) << issues[1];
  EXPECT_NE(issues[2].find("TPDO3: mapping has 72 bits"), std::string::npos) << issues[2];
  EXPECT_THROW(commission_node(*master, p), std::invalid_argument);
  p = {};
  EXPECT_FALSE(check_plan(p).empty());  // node 0
}

// A device that comes up with more PDOs valid than the plan uses (a drive shipping CiA 402's
// predefined set): each one's COB-ID is read and written back with bit 31 set, the identifier
// unchanged (CiA 301 7.5.2.35: bits 0..29 may not change while the PDO is valid); one already
// invalid is left alone; the first missing communication object ends the scan.
TEST_F(Fixture, UnusedPdosOfTheDeviceAreInvalidated) {
  server.set(0x1401, 1, 0x00000301, 4);  // RPDO2 valid
  server.set(0x1402, 1, 0x80000401, 4);  // RPDO3 already invalid
  server.set(0x1403, 1, 0x40000501, 4);  // RPDO4 valid, bit 30 set by the device
  server.set(0x1802, 1, 0x00000381, 4);  // TPDO3 valid
  server.set(0x1803, 1, 0x00000481, 4);  // TPDO4 valid
  NodeCommissioning p = drive_plan();
  p.identity.reset();
  p.reads.clear();
  p.heartbeat_producer_ms.reset();
  p.heartbeat_consumers.clear();
  p.mode_of_operation.reset();
  p.enter_pre_operational = false;
  p.start = false;
  const CommissioningReport r = commission_node(*master, p);
  ASSERT_TRUE(r.ok) << r.error;
  const std::vector<Request> scan(server.log.end() - 11, server.log.end());
  const std::vector<Request> expected{
      R(0x1401, 1), W(0x1401, 1, 0x80000301, 4),  // RPDO2
      R(0x1402, 1),                               // RPDO3: nothing to do
      R(0x1403, 1), W(0x1403, 1, 0xC0000501, 4),  // RPDO4
      R(0x1404, 1),                               // no RPDO5: end of the RPDO scan
      R(0x1802, 1), W(0x1802, 1, 0x80000381, 4),  // TPDO3
      R(0x1803, 1), W(0x1803, 1, 0x80000481, 4),  // TPDO4
      R(0x1804, 1),                               // no TPDO5
  };
  EXPECT_EQ(scan, expected);
  ASSERT_EQ(r.unused_pdos_invalid.size(), 5u);
  EXPECT_EQ(r.unused_pdos_invalid[1].index, 0x1402);
  EXPECT_EQ(r.unused_pdos_invalid[1].value, 0x80000401u);
  EXPECT_EQ(r.unused_pdos_invalid[4].index, 0x1803);
  EXPECT_EQ(r.unused_pdos_invalid[4].value, 0x80000481u);
  ASSERT_EQ(r.notes.size(), 2u);
  EXPECT_EQ(r.notes[0],
            "node 1 (drive): scanning for unused PDOs (object 0x1404:01): the device has no RPDO5 "
            "(0x06020000 Object does not exist in the object dictionary.): the RPDO scan ends "
            "here");
}

TEST_F(Fixture, UnusedPdoThatCannotBeReadStopsCommissioning) {
  server.set(0x1401, 1, 0x00000301, 4);
  server.abort_on(0x1402, 1, 0x08000000);  // general error: not "does not exist"
  const CommissioningReport r = commission_node(*master, drive_plan());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error,
            "node 1 (drive): reading the unused RPDO3 COB-ID (object 0x1402:01): aborted by the "
            "server: 0x08000000 General error.");
  EXPECT_EQ(server.log.back(), R(0x1402, 1));  // not started
}

TEST_F(Fixture, UnusedPdoScanCanBeTurnedOff) {
  server.set(0x1401, 1, 0x00000301, 4);
  NodeCommissioning p = drive_plan();
  p.invalidate_unused_pdos = false;
  ASSERT_TRUE(commission_node(*master, p).ok);
  for (const Request& q : server.log) EXPECT_NE(q.index, 0x1401) << q;
}

NodeCommissioning writes_only(std::vector<SdoValueWrite> writes) {
  NodeCommissioning p;
  p.name = "drive";
  p.node = 1;
  p.enter_pre_operational = false;
  p.start = false;
  p.invalidate_unused_pdos = false;
  p.writes = std::move(writes);
  return p;
}

TEST_F(Fixture, OptionalWriteTheDeviceLacksIsAWarning) {
  server.abort_on(0x607F, 0, 0x06020000);
  SdoValueWrite limit{0x607F, 0, 187747, 4, "max profile velocity"};
  limit.optional = true;
  limit.read_back = true;
  SdoValueWrite deadline{0x1400, 5, 50, 2, "RPDO1 event timer"};
  deadline.read_back = true;
  const CommissioningReport r = commission_node(*master, writes_only({limit, deadline}));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(server.log,
            (std::vector<Request>{W(0x607F, 0, 187747, 4), W(0x1400, 5, 50, 2), R(0x1400, 5)}));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0],
            "node 1 (drive): writing max profile velocity = 0x0002DD63 (object 0x607F:00): "
            "aborted by the server: 0x06020000 Object does not exist in the object dictionary.; "
            "not written, the device goes without");
  ASSERT_EQ(r.absent_writes.size(), 1u);
  EXPECT_EQ(r.absent_writes[0].index, 0x607F);
}

TEST_F(Fixture, ExplicitWriteTheDeviceLacksFailsNamingObjectAndAbort) {
  server.abort_on(0x1400, 5, 0x06090011);
  SdoValueWrite deadline{0x1400, 5, 50, 2, "RPDO1 event timer"};
  const CommissioningReport r = commission_node(*master, writes_only({deadline}));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error,
            "node 1 (drive): writing RPDO1 event timer = 0x0032 (object 0x1400:05): aborted by "
            "the server: 0x06090011 Sub-index does not exist.");
}

TEST_F(Fixture, OptionalWriteWithAnotherAbortStillFails) {
  server.abort_on(0x6080, 0, 0x06090030);  // value range exceeded: present, but refused
  SdoValueWrite w{0x6080, 0, 2750, 4, "max motor speed"};
  w.optional = true;
  EXPECT_FALSE(commission_node(*master, writes_only({w})).ok);
}

TEST_F(Fixture, ReadBackThatDiffersFailsCommissioning) {
  server.clamp_on(0x6072, 0, 1000);  // a drive that silently keeps at most 1000 per mille
  SdoValueWrite w{0x6072, 0, 1500, 2, "max torque"};
  w.read_back = true;
  const CommissioningReport r = commission_node(*master, writes_only({w}));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error,
            "node 1 (drive): reading back max torque (object 0x6072:00): reads 0x03E8 after "
            "writing 0x05DC");
  EXPECT_EQ(server.log, (std::vector<Request>{W(0x6072, 0, 1500, 2), R(0x6072, 0)}));
}

}  // namespace
}  // namespace antisway::drivers
