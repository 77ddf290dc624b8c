#pragma once
// CiA 301 SDO server (7.2.4.3) on the default channel of one node: requests on 0x600 + node,
// responses on 0x580 + node. Expedited and segmented upload and download with the toggle bit;
// block transfer is not supported (its command specifiers abort with 0x05040001).
//
// Every request gets exactly one response frame (or none for a client abort and for frames that
// are not SDO requests at all: DLC other than 8, or RTR, which are counted). A new initiate
// request while a segmented transfer runs starts over, as CANopen stacks commonly do. The
// segment buffer is allocated once, in the constructor.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "drivers/can/can_frame.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/object_dictionary.hpp"

namespace antisway::drivers::canopen {

struct SdoServerCounters {
  std::uint64_t requests = 0;
  std::uint64_t aborts_sent = 0;
  std::uint64_t aborts_received = 0;
  std::uint64_t malformed_requests = 0;  // not 8 bytes or RTR: ignored
  std::uint32_t last_abort_code = 0;
};

class SdoServer {
 public:
  static constexpr std::size_t kDefaultCapacity = 1024;

  SdoServer(ObjectDictionary& od, NodeId node, std::size_t capacity = kDefaultCapacity);

  // Handles one frame received on the request COB-ID. Returns true and fills `response` when
  // the server answers.
  bool on_request(const CanFrame& request, CanFrame& response);
  // Forgets a running transfer (NMT reset communication).
  void reset();

  const SdoServerCounters& counters() const { return counters_; }
  NodeId node() const { return node_; }

 private:
  enum class State { kIdle, kDownloading, kUploading };

  void on_initiate_download(const CanFrame& req, CanFrame& resp);
  void on_download_segment(const CanFrame& req, CanFrame& resp);
  void on_initiate_upload(const CanFrame& req, CanFrame& resp);
  void on_upload_segment(const CanFrame& req, CanFrame& resp);
  // A segment request of the running transfer with the expected toggle; else aborts (false).
  bool segment_in_sequence(State expected, const CanFrame& req, CanFrame& resp);
  void make_abort(CanFrame& resp, std::uint16_t index, std::uint8_t subindex, std::uint32_t code);
  void make_response(CanFrame& resp, std::uint8_t command);

  ObjectDictionary& od_;
  NodeId node_;
  std::vector<std::uint8_t> buffer_;
  State state_ = State::kIdle;
  std::uint16_t index_ = 0;
  std::uint8_t subindex_ = 0;
  std::size_t size_ = 0;    // upload: bytes to send; download: bytes received
  std::size_t offset_ = 0;  // upload: bytes sent
  std::size_t indicated_size_ = 0;
  bool size_indicated_ = false;
  bool toggle_ = false;  // expected toggle of the next segment request
  SdoServerCounters counters_;
};

}  // namespace antisway::drivers::canopen
