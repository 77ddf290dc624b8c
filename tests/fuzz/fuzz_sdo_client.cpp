// Fuzz target: the SDO client state machine fed a script of arbitrary server answers. The script
// starts uploads and downloads (expedited and segmented, of fuzzed sizes into a fuzzed buffer
// capacity), delivers fuzzed response frames (mostly on the client's response COB-ID), advances
// time through poll(), makes the bus refuse sends, and cancels. After every step the checks of
// CiA 301 7.2.4.3 and of the client's contract hold:
//  - every frame the client sends is a well-formed SDO request on 0x600 + node;
//  - a transfer ends in exactly one of the outcomes, with the object it was started for;
//  - a protocol error, a timeout and a cancel send an abort with the result's code; a server
//    abort sends nothing;
//  - a successful download sent exactly the data (reassembled here from the request frames);
//    a successful upload holds what the server's frames carried, within the capacity.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/sdo_client.hpp"
#include "tests/fuzz/fuzz_input.hpp"

namespace {

using namespace antisway::drivers;
using namespace antisway::drivers::canopen;

constexpr NodeId kServer = 5;

// Records every frame offered to it; refuses (queue full) while `refuse` is set.
class RecordingBus final : public CanBus {
 public:
  SendResult send(const CanFrame& frame) override {
    sent.push_back(frame);
    return refuse ? SendResult::kQueueFull : SendResult::kSent;
  }
  bool receive(CanFrame&) override { return false; }
  BusState state() const override { return BusState::kErrorActive; }
  BusCounters counters() const override { return {}; }

  std::vector<CanFrame> sent;
  bool refuse = false;
};

std::uint32_t u32_at(const CanFrame& f, std::size_t at) {
  return std::uint32_t{f.data[at]} | std::uint32_t{f.data[at + 1]} << 8 |
         std::uint32_t{f.data[at + 2]} << 16 | std::uint32_t{f.data[at + 3]} << 24;
}

bool names(const CanFrame& f, std::uint16_t index, std::uint8_t sub) {
  return f.data[1] == (index & 0xFF) && f.data[2] == (index >> 8) && f.data[3] == sub;
}

// What the test knows about the running transfer, independently of the client.
struct Transfer {
  bool active = false;
  bool upload = false;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::vector<std::uint8_t> download;  // the data given to start_download
  std::size_t first_sent = 0;          // bus.sent index of the initiate request
};

// The data of a download as the request frames carried it (CiA 301: expedited n = 4 - size in
// bits 3..2; segments n = 7 - unused in bits 3..1, c = last). Retries repeat a frame, so only
// frames that differ from the one before count.
std::vector<std::uint8_t> downloaded_bytes(const std::vector<CanFrame>& sent, std::size_t from) {
  std::vector<std::uint8_t> out;
  const CanFrame* previous = nullptr;
  for (std::size_t i = from; i < sent.size(); ++i) {
    const CanFrame& f = sent[i];
    if (previous && previous->data == f.data) continue;
    previous = &f;
    const unsigned ccs = f.data[0] >> 5;
    if (ccs == 1 && (f.data[0] & 0x02)) {
      const unsigned n = 4 - ((f.data[0] >> 2) & 0x03);
      out.insert(out.end(), f.data.begin() + 4, f.data.begin() + 4 + n);
    } else if (ccs == 0) {
      const unsigned n = 7 - ((f.data[0] >> 1) & 0x07);
      out.insert(out.end(), f.data.begin() + 1, f.data.begin() + 1 + n);
    }
  }
  return out;
}

void check_requests(const RecordingBus& bus, std::size_t from) {
  for (std::size_t i = from; i < bus.sent.size(); ++i) {
    const CanFrame& f = bus.sent[i];
    FUZZ_CHECK(f.id == sdo_request_cob_id(kServer) && f.len == 8 && !f.rtr && !f.extended);
    const unsigned ccs = f.data[0] >> 5;
    FUZZ_CHECK(ccs <= 4);  // no block transfer, nothing undefined
  }
}

void check_finished(const SdoClient& client, const RecordingBus& bus, const Transfer& t,
                    std::size_t sent_before_step, std::size_t capacity) {
  const SdoResult& r = client.result();
  FUZZ_CHECK(r.node == kServer && r.index == t.index && r.subindex == t.subindex);
  FUZZ_CHECK(r.reason != nullptr && r.abort_text() != nullptr && !describe(r).empty());
  const bool abort_sent_now =
      bus.sent.size() > sent_before_step && (bus.sent.back().data[0] >> 5) == 4 &&
      names(bus.sent.back(), t.index, t.subindex) && u32_at(bus.sent.back(), 4) == r.abort_code;
  switch (r.outcome) {
    case SdoOutcome::kSuccess:
      FUZZ_CHECK(r.abort_code == 0);
      if (t.upload) {
        FUZZ_CHECK(r.size == client.data().size() && r.size <= capacity);
      } else {
        FUZZ_CHECK(r.size == t.download.size());
        FUZZ_CHECK(downloaded_bytes(bus.sent, t.first_sent) == t.download);
      }
      break;
    case SdoOutcome::kServerAbort:
      FUZZ_CHECK(bus.sent.size() == sent_before_step);  // the server's abort is not answered
      break;
    case SdoOutcome::kProtocolError:
    case SdoOutcome::kTimeout:
    case SdoOutcome::kCancelled:
      FUZZ_CHECK(r.abort_code != 0 && abort_sent_now);
      break;
    case SdoOutcome::kPending:
      FUZZ_CHECK(!"a finished transfer is never pending");
  }
  if (r.outcome == SdoOutcome::kTimeout) FUZZ_CHECK(r.abort_code == sdo_abort::kTimedOut);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  antisway::fuzz::InputReader in(data, size);
  constexpr std::uint64_t kTimeoutNs = 100'000'000;
  const std::size_t capacity = 1 + in.u8() % 64;
  RecordingBus bus;
  SdoClient client(bus, kServer, kTimeoutNs, capacity);
  Transfer t;
  std::uint64_t now_ns = 1'000;
  static const bool trace = std::getenv("FUZZ_TRACE") != nullptr;  // outcomes, to check seeds

  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    const std::size_t sent_before = bus.sent.size();
    const bool was_busy = client.busy();
    switch (op & 0x07) {
      case 0:
      case 1:
      case 2: {  // a response; mostly a well-formed one on the right COB-ID
        CanFrame f;
        f.id = (op & 0x08) ? in.u16() & 0x7FF : sdo_response_cob_id(kServer);
        f.len = (op & 0x10) ? static_cast<std::uint8_t>(in.u8() % 9) : 8;
        f.rtr = (op & 0xE0) == 0xE0;
        f.extended = (op & 0xE0) == 0xC0;
        for (auto& b : f.data) b = in.u8();
        // Echo the transfer's multiplexer unless told otherwise, so the deeper states are reached.
        if (!(op & 0x20) && (f.data[0] >> 5) != 0 && (f.data[0] >> 5) != 1) {
          f.data[1] = static_cast<std::uint8_t>(t.index);
          f.data[2] = static_cast<std::uint8_t>(t.index >> 8);
          f.data[3] = t.subindex;
        }
        const bool handled = client.on_frame(f, now_ns);
        FUZZ_CHECK(handled == (!f.extended && f.id == sdo_response_cob_id(kServer)));
        if (!handled) FUZZ_CHECK(bus.sent.size() == sent_before && client.busy() == was_busy);
        break;
      }
      case 3:  // time passes
        now_ns += std::uint64_t{in.u8()} * 1'000'000;
        client.poll(now_ns);
        break;
      case 4:  // the bus refuses (or accepts again)
        bus.refuse = op & 0x08;
        break;
      case 5:
        client.cancel(op & 0x08 ? sdo_abort::kGeneralError : 0x06090030);
        break;
      default: {  // start a transfer (refused while one runs)
        const std::uint16_t index = in.u16();
        const std::uint8_t sub = in.u8();
        if (op & 0x08) {
          const auto st = client.start_upload(index, sub, now_ns);
          FUZZ_CHECK((st == SdoClient::StartStatus::kBusy) == was_busy);
          if (st == SdoClient::StartStatus::kStarted)
            t = Transfer{true, true, index, sub, {}, sent_before};
        } else {
          std::vector<std::uint8_t> bytes(in.u8() % 80);
          for (auto& b : bytes) b = in.u8();
          const auto st = client.start_download(index, sub, bytes, now_ns);
          if (was_busy) {
            FUZZ_CHECK(st == SdoClient::StartStatus::kBusy);
          } else if (bytes.empty() || bytes.size() > capacity) {
            FUZZ_CHECK(st == SdoClient::StartStatus::kInvalidSize);
          } else {
            FUZZ_CHECK(st == SdoClient::StartStatus::kStarted);
            t = Transfer{true, false, index, sub, bytes, sent_before};
          }
        }
        if (!was_busy && client.busy()) FUZZ_CHECK(bus.sent.size() == sent_before + 1);
        break;
      }
    }
    check_requests(bus, sent_before);
    if (client.busy()) {
      FUZZ_CHECK(t.active && client.result().outcome == SdoOutcome::kPending);
    } else if (t.active) {
      check_finished(client, bus, t, sent_before, capacity);
      if (trace) std::fprintf(stderr, "%s\n", describe(client.result()).c_str());
      t.active = false;
    }
  }
  return 0;
}
