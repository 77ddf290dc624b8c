// The SDO server (drivers/canopen, the slave side crane-sim runs on) against CiA 301 7.2.4.3: every
// request and response is a literal 8-byte frame written out from the protocol tables, not produced
// by the code under test.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>

#include "drivers/canopen/object_dictionary.hpp"
#include "drivers/canopen/sdo_server.hpp"

namespace antisway::drivers::canopen {
namespace {

using Bytes = std::array<std::uint8_t, 8>;
constexpr std::uint8_t kNode = 5;

class SdoServerTest : public ::testing::Test {
 protected:
  SdoServerTest() : server_(od_, kNode) {
    od_.add(0x1000, 0, OdType::kUnsigned32, OdAccess::kRo, 0x00020192, "device type");
    od_.add(0x1017, 0, OdType::kUnsigned16, OdAccess::kRw, 100, "heartbeat");
    od_.add_string(0x1008, 0, OdAccess::kConst, "crane-sim CiA 402 drive", "name");
    od_.add_string(0x2001, 0, OdAccess::kRw, "", "note", 32);
    od_.add(0x2002, 0, OdType::kUnsigned8, OdAccess::kWo, 0, "write-only command");
    OdEntry& ranged = od_.add(0x2003, 0, OdType::kInteger16, OdAccess::kRw, 0, "ranged");
    ranged.min = -100;
    ranged.max = 100;
    od_.add(0x2004, 0, OdType::kInteger8, OdAccess::kRw, 9, "mode").allowed = {9, 10};
    od_.add(0x2005, 0, OdType::kUnsigned8, OdAccess::kConst, 1, "entries");
    od_.add(0x2005, 1, OdType::kInteger32, OdAccess::kRw, 0, "value");
  }

  // Sends one request (to 0x600 + node) and returns the response bytes; fails if none.
  Bytes exchange(const Bytes& request) {
    drivers::CanFrame req;
    req.id = 0x600 + kNode;
    req.len = 8;
    req.data = request;
    drivers::CanFrame resp;
    const bool answered = server_.on_request(req, resp);
    EXPECT_TRUE(answered);
    EXPECT_EQ(resp.id, 0x580u + kNode);
    EXPECT_EQ(resp.len, 8);
    return resp.data;
  }

  ObjectDictionary od_;
  SdoServer server_;
};

TEST_F(SdoServerTest, ExpeditedUploadOfU32) {
  // ccs 2 (initiate upload) -> scs 2, e=1, s=1, n=0: 0x43; value little-endian.
  EXPECT_EQ(exchange({0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
}

TEST_F(SdoServerTest, ExpeditedUploadOfU16HasTwoUnusedBytes) {
  // n = 2 bytes without data: 0x40 | 2 << 2 | 3 = 0x4B.
  EXPECT_EQ(exchange({0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x4B, 0x17, 0x10, 0x00, 100, 0x00, 0x00, 0x00}));
}

TEST_F(SdoServerTest, ExpeditedDownloadThenUpload) {
  // 0x2B: ccs 1, n = 2, e = 1, s = 1; 500 = 0x01F4.
  EXPECT_EQ(exchange({0x2B, 0x17, 0x10, 0x00, 0xF4, 0x01, 0, 0}),
            (Bytes{0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(od_.find(0x1017, 0)->value, 500);
  // Size not indicated (0x22): the object's own size is taken.
  EXPECT_EQ(exchange({0x22, 0x17, 0x10, 0x00, 0x2C, 0x01, 0, 0}),
            (Bytes{0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(od_.find(0x1017, 0)->value, 300);
}

TEST_F(SdoServerTest, NegativeValueIsSignExtended) {
  // -5 as INTEGER32 to 0x2005 sub 1: 0x23 (n = 0).
  EXPECT_EQ(exchange({0x23, 0x05, 0x20, 0x01, 0xFB, 0xFF, 0xFF, 0xFF}),
            (Bytes{0x60, 0x05, 0x20, 0x01, 0, 0, 0, 0}));
  EXPECT_EQ(od_.find(0x2005, 1)->value, -5);
}

TEST_F(SdoServerTest, SegmentedUploadOfDeviceName) {
  // "crane-sim CiA 402 drive" is 23 bytes: 7 + 7 + 7 + 2.
  EXPECT_EQ(exchange({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x41, 0x08, 0x10, 0x00, 23, 0, 0, 0}));
  EXPECT_EQ(exchange({0x60, 0, 0, 0, 0, 0, 0, 0}),
            (Bytes{0x00, 'c', 'r', 'a', 'n', 'e', '-', 's'}));
  EXPECT_EQ(exchange({0x70, 0, 0, 0, 0, 0, 0, 0}),
            (Bytes{0x10, 'i', 'm', ' ', 'C', 'i', 'A', ' '}));
  EXPECT_EQ(exchange({0x60, 0, 0, 0, 0, 0, 0, 0}),
            (Bytes{0x00, '4', '0', '2', ' ', 'd', 'r', 'i'}));
  // Last: toggle 1, n = 5 unused (5 << 1 = 0x0A), c = 1: 0x1B.
  EXPECT_EQ(exchange({0x70, 0, 0, 0, 0, 0, 0, 0}), (Bytes{0x1B, 'v', 'e', 0, 0, 0, 0, 0}));
  // The transfer is over: another segment request is out of sequence.
  EXPECT_EQ(exchange({0x60, 0, 0, 0, 0, 0, 0, 0}),
            (Bytes{0x80, 0x00, 0x00, 0x00, 0x01, 0x00, 0x04, 0x05}));
}

TEST_F(SdoServerTest, SegmentedDownloadOfString) {
  // Initiate, size indicated (0x21), 10 bytes "0123456789".
  EXPECT_EQ(exchange({0x21, 0x01, 0x20, 0x00, 10, 0, 0, 0}),
            (Bytes{0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0}));
  // Segment 1: toggle 0, n = 0, c = 0.
  EXPECT_EQ(exchange({0x00, '0', '1', '2', '3', '4', '5', '6'}),
            (Bytes{0x20, 0, 0, 0, 0, 0, 0, 0}));
  // Segment 2: toggle 1, 3 bytes (n = 4 -> 0x08), c = 1: 0x19.
  EXPECT_EQ(exchange({0x19, '7', '8', '9', 0, 0, 0, 0}), (Bytes{0x30, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(od_.find(0x2001, 0)->text, "0123456789");
}

TEST_F(SdoServerTest, AbortUnknownObject) {
  EXPECT_EQ(exchange({0x40, 0xFF, 0x2F, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0xFF, 0x2F, 0x00, 0x00, 0x00, 0x02, 0x06}));
}

TEST_F(SdoServerTest, AbortUnknownSubIndex) {
  EXPECT_EQ(exchange({0x40, 0x05, 0x20, 0x07, 0, 0, 0, 0}),
            (Bytes{0x80, 0x05, 0x20, 0x07, 0x11, 0x00, 0x09, 0x06}));
}

TEST_F(SdoServerTest, AbortReadOfWriteOnly) {
  EXPECT_EQ(exchange({0x40, 0x02, 0x20, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0x02, 0x20, 0x00, 0x01, 0x00, 0x01, 0x06}));
}

TEST_F(SdoServerTest, AbortWriteOfReadOnlyAndConst) {
  EXPECT_EQ(exchange({0x23, 0x00, 0x10, 0x00, 1, 2, 3, 4}),
            (Bytes{0x80, 0x00, 0x10, 0x00, 0x02, 0x00, 0x01, 0x06}));
  EXPECT_EQ(exchange({0x21, 0x08, 0x10, 0x00, 3, 0, 0, 0}),
            (Bytes{0x80, 0x08, 0x10, 0x00, 0x02, 0x00, 0x01, 0x06}));
  EXPECT_EQ(od_.find(0x1000, 0)->value, 0x00020192);
}

TEST_F(SdoServerTest, AbortWrongLength) {
  // Four bytes (0x23) into an UNSIGNED16.
  EXPECT_EQ(exchange({0x23, 0x17, 0x10, 0x00, 1, 0, 0, 0}),
            (Bytes{0x80, 0x17, 0x10, 0x00, 0x10, 0x00, 0x07, 0x06}));
  // One byte (0x2F).
  EXPECT_EQ(exchange({0x2F, 0x17, 0x10, 0x00, 1, 0, 0, 0}),
            (Bytes{0x80, 0x17, 0x10, 0x00, 0x10, 0x00, 0x07, 0x06}));
  EXPECT_EQ(od_.find(0x1017, 0)->value, 100);
}

TEST_F(SdoServerTest, AbortValueRange) {
  // 101 > max 100: 0x06090031; -101 < min: 0x06090032; 8 not in {9, 10}: 0x06090030.
  EXPECT_EQ(exchange({0x2B, 0x03, 0x20, 0x00, 101, 0, 0, 0}),
            (Bytes{0x80, 0x03, 0x20, 0x00, 0x31, 0x00, 0x09, 0x06}));
  EXPECT_EQ(exchange({0x2B, 0x03, 0x20, 0x00, 0x9B, 0xFF, 0, 0}),
            (Bytes{0x80, 0x03, 0x20, 0x00, 0x32, 0x00, 0x09, 0x06}));
  EXPECT_EQ(exchange({0x2F, 0x04, 0x20, 0x00, 8, 0, 0, 0}),
            (Bytes{0x80, 0x04, 0x20, 0x00, 0x30, 0x00, 0x09, 0x06}));
  EXPECT_EQ(od_.find(0x2003, 0)->value, 0);
  EXPECT_EQ(od_.find(0x2004, 0)->value, 9);
  EXPECT_EQ(exchange({0x2B, 0x03, 0x20, 0x00, 100, 0, 0, 0}),
            (Bytes{0x60, 0x03, 0x20, 0x00, 0, 0, 0, 0}));
}

TEST_F(SdoServerTest, AbortToggleErrorInUpload) {
  EXPECT_EQ(exchange({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x41, 0x08, 0x10, 0x00, 23, 0, 0, 0}));
  // The first segment must have toggle 0.
  EXPECT_EQ(exchange({0x70, 0, 0, 0, 0, 0, 0, 0}),
            (Bytes{0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05}));
}

TEST_F(SdoServerTest, AbortToggleErrorInDownload) {
  EXPECT_EQ(exchange({0x21, 0x01, 0x20, 0x00, 10, 0, 0, 0}),
            (Bytes{0x60, 0x01, 0x20, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(exchange({0x00, '0', '1', '2', '3', '4', '5', '6'}),
            (Bytes{0x20, 0, 0, 0, 0, 0, 0, 0}));
  // Second segment repeats toggle 0.
  EXPECT_EQ(exchange({0x09, '7', '8', '9', 0, 0, 0, 0}),
            (Bytes{0x80, 0x01, 0x20, 0x00, 0x00, 0x00, 0x03, 0x05}));
  EXPECT_EQ(od_.find(0x2001, 0)->text, "");
}

TEST_F(SdoServerTest, AbortUnknownCommandSpecifier) {
  // ccs 7 is undefined; ccs 5 / 6 (block transfer) are not supported.
  EXPECT_EQ(exchange({0xE0, 0x00, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0x00, 0x10, 0x00, 0x01, 0x00, 0x04, 0x05}));
  EXPECT_EQ(exchange({0xA0, 0x00, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0x00, 0x10, 0x00, 0x01, 0x00, 0x04, 0x05}));
}

TEST_F(SdoServerTest, ClientAbortAndMalformedFramesGetNoResponse) {
  drivers::CanFrame req;
  req.id = 0x600 + kNode;
  req.len = 8;
  req.data = {0x80, 0x00, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05};
  drivers::CanFrame resp;
  EXPECT_FALSE(server_.on_request(req, resp));
  req.len = 4;
  req.data = {0x40, 0x00, 0x10, 0x00};
  EXPECT_FALSE(server_.on_request(req, resp));
  EXPECT_EQ(server_.counters().malformed_requests, 1u);
  EXPECT_EQ(server_.counters().aborts_received, 1u);
}

}  // namespace
}  // namespace antisway::drivers::canopen
