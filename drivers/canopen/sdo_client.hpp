#pragma once
// CiA 301 SDO client (7.2.4.3): expedited and segmented upload and download to one server node,
// over the default SDO channel (requests 0x600 + node, responses 0x580 + node). Block transfer
// is not implemented.
//
// Non-blocking: start a transfer, feed every received frame to on_frame() and call poll() with
// the time; the client sends its requests through the CanBus. A transfer ends in a SdoResult.
// Protocol errors from the server (wrong length, unknown command specifier, toggle bit not
// alternated, response for another object, too much data) end the transfer with an abort sent
// to the server; they are counted and carry a reason. A request the bus refuses (queue full) is
// retried on the next poll() until the response timeout.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/sdo_abort.hpp"

namespace antisway::drivers::canopen {

enum class SdoOutcome {
  kPending,  // in progress (or nothing started yet)
  kSuccess,
  kServerAbort,    // the server sent an abort
  kProtocolError,  // the client found a protocol error and sent an abort
  kTimeout,        // no response in time; abort 0x05040000 sent
  kCancelled,      // cancel() by the user; abort sent
};

const char* to_string(SdoOutcome outcome);

struct SdoResult {
  SdoOutcome outcome = SdoOutcome::kPending;
  NodeId node = 0;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t abort_code = 0;  // received or sent; 0 on success
  const char* reason = "";       // for protocol errors: what was wrong with the server's frame
  std::size_t size = 0;          // bytes transferred

  bool ok() const { return outcome == SdoOutcome::kSuccess; }
  const char* abort_text() const { return abort_code ? sdo_abort_text(abort_code) : ""; }
};

// "node 1 object 0x6060 sub 0: aborted by the server: 0x06090030 Invalid value for parameter
// (download only)."
std::string describe(const SdoResult& result);

struct SdoClientCounters {
  std::uint64_t transfers_started = 0;
  std::uint64_t malformed_frames = 0;   // protocol errors in the server's frames
  std::uint64_t unexpected_frames = 0;  // responses while idle (ignored)
  std::uint64_t aborts_sent = 0;
  std::uint64_t aborts_received = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t send_retries = 0;  // requests the bus refused and that were sent again
};

class SdoClient {
 public:
  static constexpr std::size_t kDefaultCapacity = 1024;

  // `capacity` bounds the data of one transfer (allocated once, here). Throws
  // std::invalid_argument for a node id outside 1..127 or a zero timeout.
  SdoClient(CanBus& bus, NodeId server, std::uint64_t response_timeout_ns,
            std::size_t capacity = kDefaultCapacity);

  enum class StartStatus { kStarted, kBusy, kInvalidSize };
  // Data is copied; sizes 1..4 go expedited, larger ones segmented.
  StartStatus start_download(std::uint16_t index, std::uint8_t subindex,
                             std::span<const std::uint8_t> data, std::uint64_t now_ns);
  StartStatus start_upload(std::uint16_t index, std::uint8_t subindex, std::uint64_t now_ns);

  // Returns true if the frame is on this client's response COB-ID (and was handled).
  bool on_frame(const CanFrame& frame, std::uint64_t now_ns);
  // Checks the response timeout and retries refused requests.
  void poll(std::uint64_t now_ns);
  // Aborts a running transfer (abort code 0x08000000 unless given).
  void cancel(std::uint32_t abort_code = sdo_abort::kGeneralError);

  bool busy() const { return state_ != State::kIdle; }
  const SdoResult& result() const { return result_; }
  // The uploaded bytes of the last successful upload.
  std::span<const std::uint8_t> data() const { return {buffer_.data(), size_}; }
  NodeId server() const { return node_; }
  CanBus& bus() { return bus_; }
  const SdoClientCounters& counters() const { return counters_; }
  const char* last_malformed_reason() const { return last_malformed_reason_; }

 private:
  enum class State { kIdle, kDownloadInitiate, kDownloadSegment, kUploadInitiate, kUploadSegment };

  void begin(std::uint16_t index, std::uint8_t subindex, std::uint64_t now_ns);
  void send_request(const CanFrame& frame, std::uint64_t now_ns);
  void send_next_download_segment(std::uint64_t now_ns);
  void request_upload_segment(std::uint64_t now_ns);
  void finish(SdoOutcome outcome, std::uint32_t abort_code = 0, const char* reason = "");
  void protocol_error(std::uint32_t abort_code, const char* reason);
  void send_abort(std::uint32_t abort_code);
  bool multiplexer_matches(const CanFrame& frame) const;
  void on_download_response(const CanFrame& frame, std::uint64_t now_ns);
  void on_upload_response(const CanFrame& frame, std::uint64_t now_ns);

  CanBus& bus_;
  NodeId node_;
  std::uint64_t timeout_ns_;
  std::vector<std::uint8_t> buffer_;
  State state_ = State::kIdle;
  std::uint16_t index_ = 0;
  std::uint8_t subindex_ = 0;
  std::size_t size_ = 0;                      // download: total; upload: received so far
  std::size_t offset_ = 0;                    // download: bytes sent
  std::optional<std::size_t> expected_size_;  // upload, when the server indicated it
  bool expedited_ = false;
  bool toggle_ = false;
  bool last_segment_sent_ = false;
  std::uint64_t deadline_ns_ = 0;
  std::optional<CanFrame> pending_tx_;
  SdoResult result_;
  SdoClientCounters counters_;
  const char* last_malformed_reason_ = "";
};

}  // namespace antisway::drivers::canopen
