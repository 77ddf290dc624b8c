#include "drivers/canopen/sdo_client.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "drivers/canopen/sdo_protocol.hpp"

namespace antisway::drivers::canopen {

namespace {

CanFrame request(NodeId node, std::uint8_t byte0) {
  return sdo::frame(sdo_request_cob_id(node), byte0);
}

}  // namespace

const char* to_string(SdoOutcome outcome) {
  switch (outcome) {
    case SdoOutcome::kPending:
      return "pending";
    case SdoOutcome::kSuccess:
      return "success";
    case SdoOutcome::kServerAbort:
      return "aborted by the server";
    case SdoOutcome::kProtocolError:
      return "protocol error, aborted by the client";
    case SdoOutcome::kTimeout:
      return "timed out";
    case SdoOutcome::kCancelled:
      return "cancelled";
  }
  return "unknown SDO outcome";
}

std::string describe(const SdoResult& r) {
  char head[64];
  std::snprintf(head, sizeof(head), "node %u object 0x%04X sub %u: ", static_cast<unsigned>(r.node),
                static_cast<unsigned>(r.index), static_cast<unsigned>(r.subindex));
  std::string s = std::string(head) + to_string(r.outcome);
  if (r.reason[0] != '\0') s += std::string(" (") + r.reason + ")";
  if (r.abort_code != 0) {
    char code[16];
    std::snprintf(code, sizeof(code), ": 0x%08X ", static_cast<unsigned>(r.abort_code));
    s += code;
    s += sdo_abort_text(r.abort_code);
  }
  return s;
}

SdoClient::SdoClient(CanBus& bus, NodeId server, std::uint64_t response_timeout_ns,
                     std::size_t capacity)
    : bus_(bus), node_(server), timeout_ns_(response_timeout_ns), buffer_(capacity) {
  if (!is_valid_node_id(server)) {
    throw std::invalid_argument("SDO client: server node id " + std::to_string(server) +
                                " is outside 1..127");
  }
  if (response_timeout_ns == 0) throw std::invalid_argument("SDO client: timeout must be > 0");
  if (capacity == 0) throw std::invalid_argument("SDO client: capacity must be > 0");
}

void SdoClient::begin(std::uint16_t index, std::uint8_t subindex, std::uint64_t now_ns) {
  index_ = index;
  subindex_ = subindex;
  toggle_ = false;
  last_segment_sent_ = false;
  offset_ = 0;
  expected_size_.reset();
  pending_tx_.reset();
  result_ = SdoResult{SdoOutcome::kPending, node_, index, subindex, 0, "", 0};
  deadline_ns_ = now_ns + timeout_ns_;
  ++counters_.transfers_started;
}

SdoClient::StartStatus SdoClient::start_download(std::uint16_t index, std::uint8_t subindex,
                                                 std::span<const std::uint8_t> data,
                                                 std::uint64_t now_ns) {
  if (busy()) return StartStatus::kBusy;
  if (data.empty() || data.size() > buffer_.size()) return StartStatus::kInvalidSize;
  begin(index, subindex, now_ns);
  std::copy(data.begin(), data.end(), buffer_.begin());
  size_ = data.size();
  state_ = State::kDownloadInitiate;
  expedited_ = size_ <= 4;
  CanFrame f;
  if (expedited_) {
    // 0x2F / 0x2B / 0x27 / 0x23 for 1..4 bytes.
    f = request(node_, sdo::expedited_initiate(sdo::ccs::kInitiateDownload, size_));
    std::copy(data.begin(), data.end(), f.data.begin() + sdo::kExpeditedOffset);
  } else {
    f = request(node_, sdo::segmented_initiate(sdo::ccs::kInitiateDownload));  // 0x21
    sdo::put_u32(f, sdo::kExpeditedOffset, static_cast<std::uint32_t>(size_));
  }
  sdo::put_multiplexer(f, index, subindex);
  send_request(f, now_ns);
  return StartStatus::kStarted;
}

SdoClient::StartStatus SdoClient::start_upload(std::uint16_t index, std::uint8_t subindex,
                                               std::uint64_t now_ns) {
  if (busy()) return StartStatus::kBusy;
  begin(index, subindex, now_ns);
  size_ = 0;
  state_ = State::kUploadInitiate;
  CanFrame f = request(node_, sdo::ccs::kInitiateUpload << 5);  // 0x40
  sdo::put_multiplexer(f, index, subindex);
  send_request(f, now_ns);
  return StartStatus::kStarted;
}

void SdoClient::send_request(const CanFrame& frame, std::uint64_t now_ns) {
  deadline_ns_ = now_ns + timeout_ns_;
  if (bus_.send(frame) == SendResult::kSent) {
    pending_tx_.reset();
  } else {
    pending_tx_ = frame;
  }
}

void SdoClient::send_abort(std::uint32_t abort_code) {
  ++counters_.aborts_sent;
  bus_.send(sdo::abort_frame(sdo_request_cob_id(node_), index_, subindex_, abort_code));
}

void SdoClient::finish(SdoOutcome outcome, std::uint32_t abort_code, const char* reason) {
  state_ = State::kIdle;
  pending_tx_.reset();
  result_.outcome = outcome;
  result_.abort_code = abort_code;
  result_.reason = reason;
  result_.size = outcome == SdoOutcome::kSuccess ? size_ : 0;
  if (outcome != SdoOutcome::kSuccess) size_ = 0;
}

void SdoClient::protocol_error(std::uint32_t abort_code, const char* reason) {
  ++counters_.malformed_frames;
  last_malformed_reason_ = reason;
  send_abort(abort_code);
  finish(SdoOutcome::kProtocolError, abort_code, reason);
}

void SdoClient::cancel(std::uint32_t abort_code) {
  if (!busy()) return;
  send_abort(abort_code);
  finish(SdoOutcome::kCancelled, abort_code, "cancelled by the caller");
}

void SdoClient::poll(std::uint64_t now_ns) {
  if (!busy()) return;
  if (now_ns >= deadline_ns_) {
    ++counters_.timeouts;
    send_abort(sdo_abort::kTimedOut);
    finish(SdoOutcome::kTimeout, sdo_abort::kTimedOut,
           pending_tx_ ? "the bus did not accept the request" : "no response from the server");
    return;
  }
  if (pending_tx_) {
    ++counters_.send_retries;
    if (bus_.send(*pending_tx_) == SendResult::kSent) pending_tx_.reset();
  }
}

bool SdoClient::multiplexer_matches(const CanFrame& f) const {
  return sdo::index_of(f) == index_ && sdo::subindex_of(f) == subindex_;
}

bool SdoClient::on_frame(const CanFrame& frame, std::uint64_t now_ns) {
  if (frame.extended || frame.id != sdo_response_cob_id(node_)) return false;
  if (!busy()) {
    ++counters_.unexpected_frames;
    return true;
  }
  if (frame.rtr || frame.len != 8) {
    protocol_error(
        sdo_abort::kCommandSpecifierInvalid,
        frame.rtr ? "SDO response is a remote frame" : "SDO response does not have 8 data bytes");
    return true;
  }
  if (sdo::command_specifier(frame.data[0]) == sdo::scs::kAbort) {
    ++counters_.aborts_received;
    finish(SdoOutcome::kServerAbort, sdo::get_u32(frame, sdo::kExpeditedOffset),
           multiplexer_matches(frame) ? "" : "abort names another object");
    return true;
  }
  switch (state_) {
    case State::kDownloadInitiate:
    case State::kDownloadSegment:
      on_download_response(frame, now_ns);
      break;
    case State::kUploadInitiate:
    case State::kUploadSegment:
      on_upload_response(frame, now_ns);
      break;
    case State::kIdle:
      break;
  }
  return true;
}

void SdoClient::send_next_download_segment(std::uint64_t now_ns) {
  const std::size_t n = std::min<std::size_t>(sdo::kSegmentBytes, size_ - offset_);
  const bool last = offset_ + n == size_;
  CanFrame f = request(node_, sdo::segment(sdo::ccs::kDownloadSegment, toggle_, n, last));
  std::copy_n(buffer_.begin() + static_cast<std::ptrdiff_t>(offset_), n,
              f.data.begin() + sdo::kSegmentOffset);
  offset_ += n;
  last_segment_sent_ = last;
  state_ = State::kDownloadSegment;
  send_request(f, now_ns);
}

void SdoClient::on_download_response(const CanFrame& f, std::uint64_t now_ns) {
  const std::uint8_t scs = sdo::command_specifier(f.data[0]);
  if (state_ == State::kDownloadInitiate) {
    if (scs != sdo::scs::kInitiateDownload) {
      protocol_error(sdo_abort::kCommandSpecifierInvalid,
                     "expected an initiate download response (scs 3)");
      return;
    }
    if (!multiplexer_matches(f)) {
      protocol_error(sdo_abort::kGeneralError, "download response names another object");
      return;
    }
    if (expedited_) {
      finish(SdoOutcome::kSuccess);
    } else {
      send_next_download_segment(now_ns);
    }
    return;
  }
  if (scs != sdo::scs::kDownloadSegment) {
    protocol_error(sdo_abort::kCommandSpecifierInvalid,
                   "expected a download segment response (scs 1)");
    return;
  }
  if (sdo::toggle(f.data[0]) != toggle_) {
    protocol_error(sdo_abort::kToggleBitNotAlternated,
                   "download segment response has the wrong toggle bit");
    return;
  }
  if (last_segment_sent_) {
    finish(SdoOutcome::kSuccess);
    return;
  }
  toggle_ = !toggle_;
  send_next_download_segment(now_ns);
}

void SdoClient::request_upload_segment(std::uint64_t now_ns) {
  state_ = State::kUploadSegment;
  send_request(request(node_, sdo::segment_ack(sdo::ccs::kUploadSegment, toggle_)), now_ns);
}

void SdoClient::on_upload_response(const CanFrame& f, std::uint64_t now_ns) {
  const std::uint8_t scs = sdo::command_specifier(f.data[0]);
  if (state_ == State::kUploadInitiate) {
    if (scs != sdo::scs::kInitiateUpload) {
      protocol_error(sdo_abort::kCommandSpecifierInvalid,
                     "expected an initiate upload response (scs 2)");
      return;
    }
    if (!multiplexer_matches(f)) {
      protocol_error(sdo_abort::kGeneralError, "upload response names another object");
      return;
    }
    if (sdo::expedited(f.data[0])) {
      const std::size_t n = sdo::expedited_bytes(f.data[0]);
      if (n > buffer_.size()) {
        protocol_error(sdo_abort::kOutOfMemory, "upload larger than the client's buffer");
        return;
      }
      std::copy_n(f.data.begin() + sdo::kExpeditedOffset, n, buffer_.begin());
      size_ = n;
      finish(SdoOutcome::kSuccess);
      return;
    }
    if (sdo::size_indicated(f.data[0])) {
      const std::uint32_t total = sdo::get_u32(f, sdo::kExpeditedOffset);
      if (total > buffer_.size()) {
        protocol_error(sdo_abort::kOutOfMemory, "upload size exceeds the client's buffer");
        return;
      }
      expected_size_ = total;
    }
    toggle_ = false;
    request_upload_segment(now_ns);
    return;
  }
  if (scs != sdo::scs::kUploadSegment) {
    protocol_error(sdo_abort::kCommandSpecifierInvalid,
                   "expected an upload segment response (scs 0)");
    return;
  }
  if (sdo::toggle(f.data[0]) != toggle_) {
    protocol_error(sdo_abort::kToggleBitNotAlternated,
                   "upload segment response has the wrong toggle bit");
    return;
  }
  const std::size_t n = sdo::segment_bytes(f.data[0]);
  const bool last = sdo::last_segment(f.data[0]);
  if (size_ + n > buffer_.size()) {
    protocol_error(sdo_abort::kOutOfMemory, "upload larger than the client's buffer");
    return;
  }
  if (expected_size_ && size_ + n > *expected_size_) {
    protocol_error(sdo_abort::kLengthTooHigh, "server sent more bytes than it indicated");
    return;
  }
  std::copy_n(f.data.begin() + sdo::kSegmentOffset, n,
              buffer_.begin() + static_cast<std::ptrdiff_t>(size_));
  size_ += n;
  if (last) {
    if (expected_size_ && size_ != *expected_size_) {
      protocol_error(sdo_abort::kLengthTooLow, "server sent fewer bytes than it indicated");
      return;
    }
    finish(SdoOutcome::kSuccess);
    return;
  }
  toggle_ = !toggle_;
  request_upload_segment(now_ns);
}

}  // namespace antisway::drivers::canopen
