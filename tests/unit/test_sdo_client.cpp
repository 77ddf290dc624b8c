// SDO client against CiA 301 7.2.4.3: every request and response written out byte by byte, a
// scripted server on the in-process bus checking the client's requests and answering.
#include <gtest/gtest.h>

#include <deque>
#include <string>

#include "drivers/can/inproc_bus.hpp"
#include "drivers/canopen/sdo_abort.hpp"
#include "drivers/canopen/sdo_blocking.hpp"
#include "drivers/canopen/sdo_client.hpp"

namespace antisway::drivers::canopen {
namespace {

using Bytes = std::array<std::uint8_t, 8>;
constexpr std::uint64_t kTimeoutNs = 100'000'000;

CanFrame frame(std::uint32_t id, const Bytes& b, std::uint8_t len = 8) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.data = b;
  return f;
}

// Expects the client's requests in order and answers each with the scripted reply (if any).
class ScriptedServer {
 public:
  explicit ScriptedServer(InprocBus& bus) : endpoint_(bus.attach("server")) {}
  void expect(const Bytes& request, std::optional<CanFrame> reply) {
    steps_.push_back({request, reply});
  }
  void expect(const Bytes& request, const Bytes& reply) { expect(request, frame(0x581, reply)); }
  // Handles every waiting request.
  void serve() {
    CanFrame got;
    while (endpoint_->receive(got)) {
      received_.push_back(got);
      if (steps_.empty()) {
        ADD_FAILURE() << "unexpected request, byte 0 = 0x" << std::hex << int{got.data[0]};
        continue;
      }
      const Step step = steps_.front();
      steps_.pop_front();
      EXPECT_EQ(got.id, 0x601u);
      EXPECT_EQ(got.len, 8);
      EXPECT_EQ(got.data, step.request) << "request #" << received_.size();
      if (step.reply) endpoint_->send(*step.reply);
    }
  }
  bool done() const { return steps_.empty(); }
  const std::vector<CanFrame>& received() const { return received_; }
  InprocBus::Endpoint& endpoint() { return *endpoint_; }

 private:
  struct Step {
    Bytes request;
    std::optional<CanFrame> reply;
  };
  std::unique_ptr<InprocBus::Endpoint> endpoint_;
  std::deque<Step> steps_;
  std::vector<CanFrame> received_;
};

class SdoClientTest : public ::testing::Test {
 protected:
  InprocBus bus;
  std::unique_ptr<InprocBus::Endpoint> master = bus.attach("master");
  ScriptedServer server{bus};
  SdoClient client{*master, 1, kTimeoutNs, 64};
  std::uint64_t now = 1'000'000;

  // Alternates server and client until the transfer ends (bounded, so a bug cannot hang).
  void run() {
    for (int i = 0; i < 100 && client.busy(); ++i) {
      server.serve();
      CanFrame f;
      while (master->receive(f)) client.on_frame(f, now);
      now += 1000;
      client.poll(now);
    }
    server.serve();
  }
  std::string uploaded() const { return std::string(client.data().begin(), client.data().end()); }
};

TEST_F(SdoClientTest, ExpeditedDownloadModesOfOperation) {
  // 0x6060 sub 0 = 9 (CSV) to node 1.
  server.expect({0x2F, 0x60, 0x60, 0x00, 0x09, 0x00, 0x00, 0x00},
                {0x60, 0x60, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00});
  const std::uint8_t value[] = {9};
  ASSERT_EQ(client.start_download(0x6060, 0, value, now), SdoClient::StartStatus::kStarted);
  EXPECT_TRUE(client.busy());
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kSuccess);
  EXPECT_EQ(client.result().abort_code, 0u);
}

TEST_F(SdoClientTest, ExpeditedDownloadSizes) {
  // 2, 3 and 4 bytes: command bytes 0x2B, 0x27, 0x23 (n = 4 - size in bits 3..2).
  server.expect({0x2B, 0x17, 0x10, 0x00, 0xE8, 0x03, 0x00, 0x00}, {0x60, 0x17, 0x10, 0x00});
  const std::uint8_t hb_ms[] = {0xE8, 0x03};  // 0x1017 = 1000 ms
  client.start_download(0x1017, 0, hb_ms, now);
  run();
  EXPECT_TRUE(client.result().ok());
  server.expect({0x27, 0x00, 0x20, 0x01, 0x01, 0x02, 0x03, 0x00}, {0x60, 0x00, 0x20, 0x01});
  const std::uint8_t three[] = {1, 2, 3};
  client.start_download(0x2000, 1, three, now);
  run();
  EXPECT_TRUE(client.result().ok());
  server.expect({0x23, 0x16, 0x10, 0x01, 0x64, 0x00, 0x01, 0x00}, {0x60, 0x16, 0x10, 0x01});
  const std::uint8_t consumer[] = {0x64, 0x00, 0x01, 0x00};  // 0x1016:1 node 1, 100 ms
  client.start_download(0x1016, 1, consumer, now);
  run();
  EXPECT_TRUE(client.result().ok());
  EXPECT_TRUE(server.done());
}

TEST_F(SdoClientTest, ExpeditedUploadIdentity) {
  // 0x1018 sub 1 vendor id, 4 bytes: 43 18 10 01 78 56 34 12.
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0},
                {0x43, 0x18, 0x10, 0x01, 0x78, 0x56, 0x34, 0x12});
  client.start_upload(0x1018, 1, now);
  run();
  ASSERT_TRUE(client.result().ok());
  ASSERT_EQ(client.data().size(), 4u);
  EXPECT_EQ(client.data()[0], 0x78);
  EXPECT_EQ(client.data()[3], 0x12);
  // Two bytes: 0x4B (n = 2).
  server.expect({0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0});
  client.start_upload(0x6041, 0, now);
  run();
  ASSERT_TRUE(client.result().ok());
  EXPECT_EQ(client.data().size(), 2u);
  EXPECT_EQ(client.result().size, 2u);
  // Expedited without size indication (0x42): all four bytes.
  server.expect({0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0},
                {0x42, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00});
  client.start_upload(0x1000, 0, now);
  run();
  ASSERT_TRUE(client.result().ok());
  EXPECT_EQ(client.data().size(), 4u);
}

TEST_F(SdoClientTest, SegmentedUploadOfTenByteString) {
  // 0x1008 device name "crane-sim1" (10 bytes): initiate response 41 with size 0A; segments
  // toggle 0 (7 bytes, c = 0: byte 0x00) and toggle 1 (3 bytes, n = 4, c = 1: 0x10|0x08|0x01).
  server.expect({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0});
  server.expect({0x60, 0, 0, 0, 0, 0, 0, 0}, {0x00, 'c', 'r', 'a', 'n', 'e', '-', 's'});
  server.expect({0x70, 0, 0, 0, 0, 0, 0, 0}, {0x19, 'i', 'm', '1', 0, 0, 0, 0});
  client.start_upload(0x1008, 0, now);
  run();
  EXPECT_TRUE(server.done());
  ASSERT_EQ(client.result().outcome, SdoOutcome::kSuccess) << describe(client.result());
  EXPECT_EQ(uploaded(), "crane-sim1");
}

TEST_F(SdoClientTest, SegmentedUploadWithoutSizeIndication) {
  server.expect({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0});
  server.expect({0x60, 0, 0, 0, 0, 0, 0, 0}, {0x00, '0', '1', '2', '3', '4', '5', '6'});
  server.expect({0x70, 0, 0, 0, 0, 0, 0, 0}, {0x10, '7', '8', '9', 'a', 'b', 'c', 'd'});
  server.expect({0x60, 0, 0, 0, 0, 0, 0, 0}, {0x0D, 'e', 0, 0, 0, 0, 0, 0});  // 1 byte, c = 1
  client.start_upload(0x1008, 0, now);
  run();
  ASSERT_TRUE(client.result().ok()) << describe(client.result());
  EXPECT_EQ(uploaded(), "0123456789abcde");
}

TEST_F(SdoClientTest, SegmentedDownloadOfTenBytes) {
  // Initiate 21 with size 0A; segment t=0 7 bytes (0x00), segment t=1 3 bytes n=4 c=1 (0x19);
  // responses 20 and 30.
  server.expect({0x21, 0x00, 0x20, 0x00, 0x0A, 0, 0, 0}, {0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0});
  server.expect({0x00, 'c', 'r', 'a', 'n', 'e', '-', 's'}, {0x20, 0, 0, 0, 0, 0, 0, 0});
  server.expect({0x19, 'i', 'm', '1', 0, 0, 0, 0}, {0x30, 0, 0, 0, 0, 0, 0, 0});
  const std::string text = "crane-sim1";
  client.start_download(
      0x2000, 0, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), now);
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kSuccess) << describe(client.result());
  EXPECT_EQ(client.result().size, 10u);
}

TEST_F(SdoClientTest, SegmentedDownloadOfExactlySevenBytesIsOneLastSegment) {
  server.expect({0x21, 0x00, 0x20, 0x00, 0x07, 0, 0, 0}, {0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0});
  server.expect({0x01, 1, 2, 3, 4, 5, 6, 7}, {0x20, 0, 0, 0, 0, 0, 0, 0});
  const std::uint8_t seven[] = {1, 2, 3, 4, 5, 6, 7};
  client.start_download(0x2000, 0, seven, now);
  run();
  EXPECT_TRUE(client.result().ok()) << describe(client.result());
}

TEST_F(SdoClientTest, ToggleBitErrorAbortsWith05030000) {
  server.expect({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0});
  server.expect({0x60, 0, 0, 0, 0, 0, 0, 0}, {0x00, 'c', 'r', 'a', 'n', 'e', '-', 's'});
  // Second segment answered with toggle 0 again (0x09 instead of 0x19).
  server.expect({0x70, 0, 0, 0, 0, 0, 0, 0}, frame(0x581, {0x09, 'i', 'm', '1', 0, 0, 0, 0}));
  server.expect({0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05}, std::nullopt);
  client.start_upload(0x1008, 0, now);
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kProtocolError);
  EXPECT_EQ(client.result().abort_code, 0x05030000u);
  EXPECT_STREQ(client.result().abort_text(), "Toggle bit not alternated.");
  EXPECT_EQ(client.counters().malformed_frames, 1u);
  EXPECT_EQ(client.counters().aborts_sent, 1u);
  EXPECT_STRNE(client.last_malformed_reason(), "");
  EXPECT_TRUE(client.data().empty());
}

TEST_F(SdoClientTest, DownloadSegmentToggleErrorAborts) {
  server.expect({0x21, 0x00, 0x20, 0x00, 0x0A, 0, 0, 0}, {0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0});
  server.expect({0x00, 0, 1, 2, 3, 4, 5, 6}, frame(0x581, {0x30, 0, 0, 0, 0, 0, 0, 0}));
  server.expect({0x80, 0x00, 0x20, 0x00, 0x00, 0x00, 0x03, 0x05}, std::nullopt);
  const std::uint8_t ten[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  client.start_download(0x2000, 0, ten, now);
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().abort_code, sdo_abort::kToggleBitNotAlternated);
}

TEST_F(SdoClientTest, ServerAbortIsReportedWithText) {
  // Node refuses 0x6060 = 0x7F: abort 0x06090030 "invalid value".
  server.expect({0x2F, 0x60, 0x60, 0x00, 0x7F, 0, 0, 0},
                {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06});
  const std::uint8_t value[] = {0x7F};
  client.start_download(0x6060, 0, value, now);
  run();
  EXPECT_TRUE(server.done());  // and no abort is sent back
  EXPECT_EQ(client.result().outcome, SdoOutcome::kServerAbort);
  EXPECT_EQ(client.result().abort_code, 0x06090030u);
  EXPECT_EQ(client.counters().aborts_received, 1u);
  EXPECT_EQ(client.counters().aborts_sent, 0u);
  EXPECT_EQ(describe(client.result()),
            "node 1 object 0x6060 sub 0: aborted by the server: 0x06090030 Invalid value for "
            "parameter (download only).");
}

TEST_F(SdoClientTest, UploadOfMissingObjectAborted) {
  server.expect({0x40, 0x34, 0x12, 0x00, 0, 0, 0, 0},
                {0x80, 0x34, 0x12, 0x00, 0x00, 0x00, 0x02, 0x06});
  client.start_upload(0x1234, 0, now);
  run();
  EXPECT_EQ(client.result().abort_code, sdo_abort::kObjectDoesNotExist);
  EXPECT_STREQ(client.result().abort_text(), "Object does not exist in the object dictionary.");
}

TEST_F(SdoClientTest, TimeoutSendsAbort05040000) {
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}, std::nullopt);  // the server stays silent
  server.expect({0x80, 0x18, 0x10, 0x01, 0x00, 0x00, 0x04, 0x05}, std::nullopt);
  const std::uint64_t start = now;
  client.start_upload(0x1018, 1, start);
  server.serve();
  client.poll(start + kTimeoutNs - 1);
  EXPECT_TRUE(client.busy());
  client.poll(start + kTimeoutNs);
  EXPECT_FALSE(client.busy());
  server.serve();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kTimeout);
  EXPECT_EQ(client.result().abort_code, 0x05040000u);
  EXPECT_STREQ(client.result().abort_text(), "SDO protocol timed out.");
  EXPECT_EQ(client.counters().timeouts, 1u);
}

TEST_F(SdoClientTest, EachSegmentRestartsTheTimeout) {
  server.expect({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, std::nullopt);
  client.start_upload(0x1008, 0, 0);
  server.serve();
  client.on_frame(frame(0x581, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0}), kTimeoutNs - 10);
  client.poll(kTimeoutNs + 10);  // past the first deadline, not the second
  EXPECT_TRUE(client.busy());
  client.poll(2 * kTimeoutNs - 10);
  EXPECT_FALSE(client.busy());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kTimeout);
}

TEST_F(SdoClientTest, UnknownCommandSpecifierAborts05040001) {
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0},
                frame(0x581, {0xE0, 0x18, 0x10, 0x01, 0, 0, 0, 0}));
  server.expect({0x80, 0x18, 0x10, 0x01, 0x01, 0x00, 0x04, 0x05}, std::nullopt);
  client.start_upload(0x1018, 1, now);
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kProtocolError);
  EXPECT_EQ(client.result().abort_code, 0x05040001u);
  EXPECT_EQ(client.counters().malformed_frames, 1u);
}

TEST_F(SdoClientTest, BlockTransferResponseIsNotUnderstood) {
  // scs 6 (block upload) to an ordinary upload request.
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0},
                frame(0x581, {0xC4, 0x18, 0x10, 0x01, 0, 0, 0, 0}));
  server.expect({0x80, 0x18, 0x10, 0x01, 0x01, 0x00, 0x04, 0x05}, std::nullopt);
  client.start_upload(0x1018, 1, now);
  run();
  EXPECT_EQ(client.result().abort_code, sdo_abort::kCommandSpecifierInvalid);
}

TEST_F(SdoClientTest, WrongLengthResponseIsMalformed) {
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}, frame(0x581, {0x43, 0x18, 0x10, 0x01}, 4));
  server.expect({0x80, 0x18, 0x10, 0x01, 0x01, 0x00, 0x04, 0x05}, std::nullopt);
  client.start_upload(0x1018, 1, now);
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kProtocolError);
  EXPECT_NE(std::string(client.result().reason).find("8 data bytes"), std::string::npos);
  EXPECT_EQ(client.counters().malformed_frames, 1u);
}

TEST_F(SdoClientTest, ResponseForAnotherObjectAbortsWithGeneralError) {
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}, {0x43, 0x18, 0x10, 0x02, 1, 2, 3, 4});
  server.expect({0x80, 0x18, 0x10, 0x01, 0x00, 0x00, 0x00, 0x08}, std::nullopt);
  client.start_upload(0x1018, 1, now);
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().abort_code, 0x08000000u);
}

TEST_F(SdoClientTest, MoreDataThanIndicatedAborts) {
  server.expect({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, {0x41, 0x08, 0x10, 0x00, 0x03, 0, 0, 0});
  server.expect({0x60, 0, 0, 0, 0, 0, 0, 0}, {0x01, 1, 2, 3, 4, 5, 6, 7});  // 7 > 3
  server.expect({0x80, 0x08, 0x10, 0x00, 0x12, 0x00, 0x07, 0x06}, std::nullopt);
  client.start_upload(0x1008, 0, now);
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().abort_code, sdo_abort::kLengthTooHigh);
}

TEST_F(SdoClientTest, UploadLargerThanBufferAbortsOutOfMemory) {
  server.expect({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, {0x41, 0x08, 0x10, 0x00, 0x00, 0x01, 0, 0});
  server.expect({0x80, 0x08, 0x10, 0x00, 0x05, 0x00, 0x04, 0x05}, std::nullopt);
  client.start_upload(0x1008, 0, now);  // 256 bytes into a 64-byte client
  run();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().abort_code, sdo_abort::kOutOfMemory);
}

TEST_F(SdoClientTest, FramesWhileIdleOrForOtherNodesAreIgnored) {
  EXPECT_TRUE(client.on_frame(frame(0x581, {0x60, 0, 0, 0, 0, 0, 0, 0}), now));
  EXPECT_EQ(client.counters().unexpected_frames, 1u);
  EXPECT_FALSE(client.on_frame(frame(0x582, {0x60, 0, 0, 0, 0, 0, 0, 0}), now));
  EXPECT_FALSE(client.busy());
  CanFrame got;
  EXPECT_FALSE(server.endpoint().receive(got));  // no abort for stray frames
}

TEST_F(SdoClientTest, BusyAndInvalidStarts) {
  const std::uint8_t v[] = {1};
  EXPECT_EQ(client.start_download(0x2000, 0, {}, now), SdoClient::StartStatus::kInvalidSize);
  std::vector<std::uint8_t> big(65);
  EXPECT_EQ(client.start_download(0x2000, 0, big, now), SdoClient::StartStatus::kInvalidSize);
  EXPECT_EQ(client.start_upload(0x2000, 0, now), SdoClient::StartStatus::kStarted);
  EXPECT_EQ(client.start_download(0x2000, 0, v, now), SdoClient::StartStatus::kBusy);
  EXPECT_THROW(SdoClient(*master, 0, kTimeoutNs), std::invalid_argument);
  EXPECT_THROW(SdoClient(*master, 1, 0), std::invalid_argument);
}

TEST_F(SdoClientTest, RefusedRequestIsRetriedOnPoll) {
  master->inject_send_result(SendResult::kQueueFull);
  client.start_upload(0x1018, 1, now);
  server.serve();
  EXPECT_TRUE(server.received().empty());
  master->inject_send_result(std::nullopt);
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}, {0x43, 0x18, 0x10, 0x01, 1, 0, 0, 0});
  client.poll(now + 1000);
  EXPECT_EQ(client.counters().send_retries, 1u);
  run();
  EXPECT_TRUE(client.result().ok());
}

TEST_F(SdoClientTest, CancelSendsAbort) {
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}, std::nullopt);
  server.expect({0x80, 0x18, 0x10, 0x01, 0x00, 0x00, 0x00, 0x08}, std::nullopt);
  client.start_upload(0x1018, 1, now);
  client.cancel();
  server.serve();
  EXPECT_TRUE(server.done());
  EXPECT_EQ(client.result().outcome, SdoOutcome::kCancelled);
}

TEST_F(SdoClientTest, BlockingWrapperPumpsBusAndForwardsOtherFrames) {
  server.expect({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}, {0x41, 0x08, 0x10, 0x00, 0x0A, 0, 0, 0});
  server.expect({0x60, 0, 0, 0, 0, 0, 0, 0}, {0x00, 'c', 'r', 'a', 'n', 'e', '-', 's'});
  server.expect({0x70, 0, 0, 0, 0, 0, 0, 0}, {0x19, 'i', 'm', '1', 0, 0, 0, 0});
  server.endpoint().send(frame(0x701, {0x7F}, 1));  // a heartbeat arrives meanwhile
  std::vector<std::uint32_t> others;
  BlockingSdoOptions options;
  options.idle = [&] { server.serve(); };
  options.other_frames = [&](const CanFrame& f) { others.push_back(f.id); };
  std::vector<std::uint8_t> out;
  const SdoResult r = sdo_upload(client, 0x1008, 0, out, options);
  ASSERT_TRUE(r.ok()) << describe(r);
  EXPECT_EQ(std::string(out.begin(), out.end()), "crane-sim1");
  EXPECT_EQ(others, (std::vector<std::uint32_t>{0x701}));

  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0},
                {0x43, 0x18, 0x10, 0x01, 0x78, 0x56, 0x34, 0x12});
  std::uint32_t vendor = 0;
  ASSERT_TRUE(sdo_upload_value(client, 0x1018, 1, vendor, options).ok());
  EXPECT_EQ(vendor, 0x12345678u);

  server.expect({0x2B, 0x17, 0x10, 0x00, 0xE8, 0x03, 0, 0}, {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0});
  EXPECT_TRUE(sdo_download_value<std::uint16_t>(client, 0x1017, 0, 1000, options).ok());

  server.expect({0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0});
  std::uint32_t wrong_size = 0;
  const SdoResult size_mismatch = sdo_upload_value(client, 0x6041, 0, wrong_size, options);
  EXPECT_EQ(size_mismatch.abort_code, sdo_abort::kLengthMismatch);
  EXPECT_TRUE(server.done());
}

TEST_F(SdoClientTest, BlockingWrapperEndsOnTimeout) {
  server.expect({0x40, 0x18, 0x10, 0x01, 0, 0, 0, 0}, std::nullopt);
  server.expect({0x80, 0x18, 0x10, 0x01, 0x00, 0x00, 0x04, 0x05}, std::nullopt);
  SdoClient quick(*master, 1, 2'000'000);  // 2 ms response timeout
  BlockingSdoOptions options;
  options.idle = [&] { server.serve(); };
  std::vector<std::uint8_t> out;
  const SdoResult r = sdo_upload(quick, 0x1018, 1, out, options);
  server.serve();
  EXPECT_EQ(r.outcome, SdoOutcome::kTimeout);
  EXPECT_TRUE(server.done());
}

TEST(SdoAbort, TextsFromCia301) {
  EXPECT_STREQ(sdo_abort_text(0x05030000), "Toggle bit not alternated.");
  EXPECT_STREQ(sdo_abort_text(0x05040000), "SDO protocol timed out.");
  EXPECT_STREQ(sdo_abort_text(0x05040001), "Client/server command specifier not valid or unknown.");
  EXPECT_STREQ(sdo_abort_text(0x06010000), "Unsupported access to an object.");
  EXPECT_STREQ(sdo_abort_text(0x06010001), "Attempt to read a write only object.");
  EXPECT_STREQ(sdo_abort_text(0x06010002), "Attempt to write a read only object.");
  EXPECT_STREQ(sdo_abort_text(0x06020000), "Object does not exist in the object dictionary.");
  EXPECT_STREQ(sdo_abort_text(0x06040041), "Object cannot be mapped to the PDO.");
  EXPECT_STREQ(sdo_abort_text(0x06040042),
               "The number and length of the objects to be mapped would exceed PDO length.");
  EXPECT_STREQ(sdo_abort_text(0x06040043), "General parameter incompatibility reason.");
  EXPECT_STREQ(sdo_abort_text(0x06040047), "General internal incompatibility in the device.");
  EXPECT_STREQ(sdo_abort_text(0x06060000), "Access failed due to an hardware error.");
  EXPECT_STREQ(sdo_abort_text(0x06070010),
               "Data type does not match, length of service parameter does not match.");
  EXPECT_STREQ(sdo_abort_text(0x06070012),
               "Data type does not match, length of service parameter too high.");
  EXPECT_STREQ(sdo_abort_text(0x06070013),
               "Data type does not match, length of service parameter too low.");
  EXPECT_STREQ(sdo_abort_text(0x06090011), "Sub-index does not exist.");
  EXPECT_STREQ(sdo_abort_text(0x06090030), "Invalid value for parameter (download only).");
  EXPECT_STREQ(sdo_abort_text(0x06090031), "Value of parameter written too high (download only).");
  EXPECT_STREQ(sdo_abort_text(0x06090032), "Value of parameter written too low (download only).");
  EXPECT_STREQ(sdo_abort_text(0x06090036), "Maximum value is less than minimum value.");
  EXPECT_STREQ(sdo_abort_text(0x060A0023), "Resource not available: SDO connection.");
  EXPECT_STREQ(sdo_abort_text(0x08000000), "General error.");
  EXPECT_STREQ(sdo_abort_text(0x08000020),
               "Data cannot be transferred or stored to the application.");
  EXPECT_STREQ(sdo_abort_text(0x08000021),
               "Data cannot be transferred or stored to the application because of local control.");
  EXPECT_STREQ(sdo_abort_text(0x08000022),
               "Data cannot be transferred or stored to the application because of the present "
               "device state.");
  EXPECT_NE(std::string(sdo_abort_text(0x08000023)).find("no object dictionary is present"),
            std::string::npos);
  EXPECT_STREQ(sdo_abort_text(0x08000024), "No data available.");
  EXPECT_STREQ(sdo_abort_text(0x12345678), "unknown SDO abort code");
}

}  // namespace
}  // namespace antisway::drivers::canopen
