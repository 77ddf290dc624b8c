#include "tools/crane_sim/sdo_server.hpp"

#include <algorithm>
#include <span>

#include "drivers/canopen/sdo_abort.hpp"

namespace antisway::crane_sim {

namespace abort = drivers::canopen::sdo_abort;
using drivers::CanFrame;

namespace {

// Client command specifiers (bits 7..5 of byte 0).
constexpr std::uint8_t kCcsDownloadSegment = 0;
constexpr std::uint8_t kCcsInitiateDownload = 1;
constexpr std::uint8_t kCcsInitiateUpload = 2;
constexpr std::uint8_t kCcsUploadSegment = 3;
constexpr std::uint8_t kCcsAbort = 4;

// Server command specifiers as the top bits of the response byte 0.
constexpr std::uint8_t kScsUploadSegment = 0x00;
constexpr std::uint8_t kScsDownloadSegment = 0x20;
constexpr std::uint8_t kScsInitiateUpload = 0x40;
constexpr std::uint8_t kScsInitiateDownload = 0x60;
constexpr std::uint8_t kScsAbort = 0x80;

std::uint16_t index_of(const CanFrame& f) {
  return static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
}

}  // namespace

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
  resp = CanFrame{};
  resp.id = drivers::canopen::sdo_response_cob_id(node_);
  resp.len = 8;
  resp.data[0] = command;
}

void SdoServer::make_abort(CanFrame& resp, std::uint16_t index, std::uint8_t subindex,
                           std::uint32_t code) {
  make_response(resp, kScsAbort);
  resp.data[1] = static_cast<std::uint8_t>(index);
  resp.data[2] = static_cast<std::uint8_t>(index >> 8);
  resp.data[3] = subindex;
  for (int b = 0; b < 4; ++b) resp.data[4 + b] = static_cast<std::uint8_t>(code >> (8 * b));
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
  const std::uint8_t ccs = request.data[0] >> 5;
  switch (ccs) {
    case kCcsInitiateDownload:
      on_initiate_download(request, response);
      return true;
    case kCcsDownloadSegment:
      on_download_segment(request, response);
      return true;
    case kCcsInitiateUpload:
      on_initiate_upload(request, response);
      return true;
    case kCcsUploadSegment:
      on_upload_segment(request, response);
      return true;
    case kCcsAbort:
      ++counters_.aborts_received;
      reset();
      return false;
    default:  // 5, 6: block upload / download (not supported), 7: undefined
      make_abort(response, index_of(request), request.data[3], abort::kCommandSpecifierInvalid);
      return true;
  }
}

void SdoServer::on_initiate_download(const CanFrame& req, CanFrame& resp) {
  reset();
  const std::uint16_t index = index_of(req);
  const std::uint8_t sub = req.data[3];
  const bool expedited = req.data[0] & 0x02;
  const bool size_indicated = req.data[0] & 0x01;
  if (const std::uint32_t code = od_.check_write(index, sub)) {
    make_abort(resp, index, sub, code);
    return;
  }
  if (expedited) {
    std::size_t n = 4;
    if (size_indicated) {
      n = 4 - ((req.data[0] >> 2) & 0x03);
    } else {
      // Size not indicated: the object's own size (CiA 301 leaves it to the server).
      const std::size_t object_size = od_.max_size(index, sub);
      n = std::min<std::size_t>(4, object_size == 0 ? 4 : object_size);
    }
    const std::uint32_t code = od_.write_bytes(index, sub, std::span(req.data).subspan(4, n));
    if (code != 0) {
      make_abort(resp, index, sub, code);
      return;
    }
  } else {
    index_ = index;
    subindex_ = sub;
    size_indicated_ = size_indicated;
    if (size_indicated) {
      indicated_size_ =
          req.data[4] | (req.data[5] << 8) | (req.data[6] << 16) | (std::size_t{req.data[7]} << 24);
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
  make_response(resp, kScsInitiateDownload);
  resp.data[1] = static_cast<std::uint8_t>(index);
  resp.data[2] = static_cast<std::uint8_t>(index >> 8);
  resp.data[3] = sub;
}

void SdoServer::on_download_segment(const CanFrame& req, CanFrame& resp) {
  if (state_ != State::kDownloading) {
    make_abort(resp, index_, subindex_, abort::kCommandSpecifierInvalid);
    return;
  }
  const bool toggle = req.data[0] & 0x10;
  if (toggle != toggle_) {
    make_abort(resp, index_, subindex_, abort::kToggleBitNotAlternated);
    return;
  }
  const std::size_t n = 7 - ((req.data[0] >> 1) & 0x07);
  const bool last = req.data[0] & 0x01;
  if (size_ + n > buffer_.size()) {
    make_abort(resp, index_, subindex_, abort::kLengthTooHigh);
    return;
  }
  std::copy_n(req.data.begin() + 1, n, buffer_.begin() + static_cast<std::ptrdiff_t>(size_));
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
  make_response(resp, static_cast<std::uint8_t>(kScsDownloadSegment | (toggle ? 0x10 : 0x00)));
}

void SdoServer::on_initiate_upload(const CanFrame& req, CanFrame& resp) {
  reset();
  const std::uint16_t index = index_of(req);
  const std::uint8_t sub = req.data[3];
  std::size_t size = 0;
  // The whole value is copied at the initiate, so a segmented upload sees one consistent value.
  const std::uint32_t code = od_.read_bytes(index, sub, buffer_, size);
  if (code != 0) {
    make_abort(resp, index, sub, code);
    return;
  }
  if (size >= 1 && size <= 4) {
    // Expedited, size indicated: n = number of bytes that do not contain data.
    make_response(resp, static_cast<std::uint8_t>(kScsInitiateUpload | ((4 - size) << 2) | 0x03));
    std::copy_n(buffer_.begin(), size, resp.data.begin() + 4);
  } else {
    make_response(resp, kScsInitiateUpload | 0x01);
    for (int b = 0; b < 4; ++b) resp.data[4 + b] = static_cast<std::uint8_t>(size >> (8 * b));
    state_ = State::kUploading;
    index_ = index;
    subindex_ = sub;
    size_ = size;
    offset_ = 0;
    toggle_ = false;
  }
  resp.data[1] = static_cast<std::uint8_t>(index);
  resp.data[2] = static_cast<std::uint8_t>(index >> 8);
  resp.data[3] = sub;
}

void SdoServer::on_upload_segment(const CanFrame& req, CanFrame& resp) {
  if (state_ != State::kUploading) {
    make_abort(resp, index_, subindex_, abort::kCommandSpecifierInvalid);
    return;
  }
  const bool toggle = req.data[0] & 0x10;
  if (toggle != toggle_) {
    make_abort(resp, index_, subindex_, abort::kToggleBitNotAlternated);
    return;
  }
  const std::size_t n = std::min<std::size_t>(7, size_ - offset_);
  const bool last = offset_ + n == size_;
  make_response(resp, static_cast<std::uint8_t>(kScsUploadSegment | (toggle ? 0x10 : 0x00) |
                                                ((7 - n) << 1) | (last ? 0x01 : 0x00)));
  std::copy_n(buffer_.begin() + static_cast<std::ptrdiff_t>(offset_), n, resp.data.begin() + 1);
  offset_ += n;
  if (last) {
    reset();
  } else {
    toggle_ = !toggle_;
  }
}

}  // namespace antisway::crane_sim
