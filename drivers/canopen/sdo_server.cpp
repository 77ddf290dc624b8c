#include "drivers/canopen/sdo_server.hpp"

#include <algorithm>
#include <span>

#include "drivers/canopen/sdo_abort.hpp"
#include "drivers/canopen/sdo_protocol.hpp"

namespace antisway::drivers::canopen {

namespace abort = sdo_abort;

SdoServer::SdoServer(ObjectDictionary& od, drivers::canopen::NodeId node, std::size_t capacity)
    : od_(od), node_(node), buffer_(capacity) {}

void SdoServer::reset() {
  state_ = State::kIdle;
  index_ = 0;  // an out-of-sequence segment aborts with multiplexer 0: no transfer is running
  subindex_ = 0;
  size_ = offset_ = indicated_size_ = 0;
  size_indicated_ = false;
  toggle_ = false;
}

void SdoServer::make_response(CanFrame& resp, std::uint8_t command) {
  resp = sdo::frame(sdo_response_cob_id(node_), command);
}

void SdoServer::make_abort(CanFrame& resp, std::uint16_t index, std::uint8_t subindex,
                           std::uint32_t code) {
  resp = sdo::abort_frame(sdo_response_cob_id(node_), index, subindex, code);
  ++counters_.aborts_sent;
  counters_.last_abort_code = code;
  reset();
}

bool SdoServer::on_request(const CanFrame& request, CanFrame& response) {
  if (request.len != 8 || request.rtr) {
    ++counters_.malformed_requests;
    return false;
  }
  ++counters_.requests;
  switch (sdo::command_specifier(request.data[0])) {
    case sdo::ccs::kInitiateDownload:
      on_initiate_download(request, response);
      return true;
    case sdo::ccs::kDownloadSegment:
      on_download_segment(request, response);
      return true;
    case sdo::ccs::kInitiateUpload:
      on_initiate_upload(request, response);
      return true;
    case sdo::ccs::kUploadSegment:
      on_upload_segment(request, response);
      return true;
    case sdo::ccs::kAbort:
      ++counters_.aborts_received;
      reset();
      return false;
    default:  // 5, 6: block upload / download (not supported), 7: undefined
      make_abort(response, sdo::index_of(request), sdo::subindex_of(request),
                 abort::kCommandSpecifierInvalid);
      return true;
  }
}

void SdoServer::on_initiate_download(const CanFrame& req, CanFrame& resp) {
  reset();
  const std::uint16_t index = sdo::index_of(req);
  const std::uint8_t sub = sdo::subindex_of(req);
  const bool expedited = sdo::expedited(req.data[0]);
  const bool size_indicated = sdo::size_indicated(req.data[0]);
  if (const std::uint32_t code = od_.check_write(index, sub)) {
    make_abort(resp, index, sub, code);
    return;
  }
  if (expedited) {
    std::size_t n = sdo::expedited_bytes(req.data[0]);
    if (!size_indicated) {
      // Size not indicated: the object's own size (CiA 301 leaves it to the server).
      const std::size_t object_size = od_.max_size(index, sub);
      n = std::min(sdo::kMaxExpeditedBytes,
                   object_size == 0 ? sdo::kMaxExpeditedBytes : object_size);
    }
    const std::uint32_t code =
        od_.write_bytes(index, sub, std::span(req.data).subspan(sdo::kExpeditedOffset, n));
    if (code != 0) {
      make_abort(resp, index, sub, code);
      return;
    }
  } else {
    index_ = index;
    subindex_ = sub;
    size_indicated_ = size_indicated;
    if (size_indicated) {
      indicated_size_ = sdo::get_u32(req, sdo::kExpeditedOffset);
      const OdEntry* e = od_.find(index, sub);
      if (e->type != OdType::kVisibleString && indicated_size_ != od_type_size(e->type)) {
        make_abort(resp, index, sub, abort::kLengthMismatch);
        return;
      }
      if (indicated_size_ > buffer_.size() ||
          (e->type == OdType::kVisibleString && indicated_size_ > e->text_capacity)) {
        make_abort(resp, index, sub, abort::kLengthTooHigh);
        return;
      }
    }
    state_ = State::kDownloading;
    size_ = 0;
    toggle_ = false;
  }
  make_response(resp, sdo::scs::kInitiateDownload << 5);  // 0x60
  sdo::put_multiplexer(resp, index, sub);
}

bool SdoServer::segment_in_sequence(State expected, const CanFrame& req, CanFrame& resp) {
  if (state_ != expected) {
    make_abort(resp, index_, subindex_, abort::kCommandSpecifierInvalid);
    return false;
  }
  if (sdo::toggle(req.data[0]) != toggle_) {
    make_abort(resp, index_, subindex_, abort::kToggleBitNotAlternated);
    return false;
  }
  return true;
}

void SdoServer::on_download_segment(const CanFrame& req, CanFrame& resp) {
  if (!segment_in_sequence(State::kDownloading, req, resp)) return;
  const bool toggle = toggle_;
  const std::size_t n = sdo::segment_bytes(req.data[0]);
  const bool last = sdo::last_segment(req.data[0]);
  if (size_ + n > buffer_.size()) {
    make_abort(resp, index_, subindex_, abort::kLengthTooHigh);
    return;
  }
  std::copy_n(req.data.begin() + sdo::kSegmentOffset, n,
              buffer_.begin() + static_cast<std::ptrdiff_t>(size_));
  size_ += n;
  const std::uint16_t index = index_;
  const std::uint8_t sub = subindex_;
  if (last) {
    if (size_indicated_ && size_ != indicated_size_) {
      make_abort(resp, index, sub, abort::kLengthMismatch);
      return;
    }
    const std::uint32_t code = od_.write_bytes(index, sub, std::span(buffer_).first(size_));
    if (code != 0) {
      make_abort(resp, index, sub, code);
      return;
    }
    reset();
  } else {
    toggle_ = !toggle_;
  }
  make_response(resp, sdo::segment_ack(sdo::scs::kDownloadSegment, toggle));
}

void SdoServer::on_initiate_upload(const CanFrame& req, CanFrame& resp) {
  reset();
  const std::uint16_t index = sdo::index_of(req);
  const std::uint8_t sub = sdo::subindex_of(req);
  std::size_t size = 0;
  // The whole value is copied at the initiate, so a segmented upload sees one consistent value.
  const std::uint32_t code = od_.read_bytes(index, sub, buffer_, size);
  if (code != 0) {
    make_abort(resp, index, sub, code);
    return;
  }
  if (size >= 1 && size <= sdo::kMaxExpeditedBytes) {
    make_response(resp, sdo::expedited_initiate(sdo::scs::kInitiateUpload, size));
    std::copy_n(buffer_.begin(), size, resp.data.begin() + sdo::kExpeditedOffset);
  } else {
    make_response(resp, sdo::segmented_initiate(sdo::scs::kInitiateUpload));
    sdo::put_u32(resp, sdo::kExpeditedOffset, static_cast<std::uint32_t>(size));
    state_ = State::kUploading;
    index_ = index;
    subindex_ = sub;
    size_ = size;
    offset_ = 0;
    toggle_ = false;
  }
  sdo::put_multiplexer(resp, index, sub);
}

void SdoServer::on_upload_segment(const CanFrame& req, CanFrame& resp) {
  if (!segment_in_sequence(State::kUploading, req, resp)) return;
  const bool toggle = toggle_;
  const std::size_t n = std::min(sdo::kSegmentBytes, size_ - offset_);
  const bool last = offset_ + n == size_;
  make_response(resp, sdo::segment(sdo::scs::kUploadSegment, toggle, n, last));
  std::copy_n(buffer_.begin() + static_cast<std::ptrdiff_t>(offset_), n,
              resp.data.begin() + sdo::kSegmentOffset);
  offset_ += n;
  if (last) {
    reset();
  } else {
    toggle_ = !toggle_;
  }
}

}  // namespace antisway::drivers::canopen
