#include "drivers/can/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace antisway::drivers {

namespace {

[[noreturn]] void fail(int err, const std::string& interface_name, const std::string& step) {
  throw SocketCanError(err, "SocketCAN '" + interface_name + "': " + step);
}

}  // namespace

std::uint32_t to_socketcan_id(const CanFrame& frame) {
  std::uint32_t id =
      frame.extended ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  if (frame.rtr) id |= CAN_RTR_FLAG;
  return id;
}

bool from_socketcan_id(std::uint32_t can_id, CanFrame& frame) {
  if (can_id & CAN_ERR_FLAG) {
    frame.id = can_id & CAN_ERR_MASK;
    frame.extended = false;
    frame.rtr = false;
    return true;
  }
  frame.extended = can_id & CAN_EFF_FLAG;
  frame.rtr = can_id & CAN_RTR_FLAG;
  frame.id = frame.extended ? (can_id & CAN_EFF_MASK) : (can_id & CAN_SFF_MASK);
  return false;
}

void to_socketcan_filter(const CanFilter& filter, std::uint32_t& can_id, std::uint32_t& can_mask) {
  const std::uint32_t id_mask = filter.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
  can_id = (filter.id & id_mask) | (filter.extended ? CAN_EFF_FLAG : 0u);
  can_mask = (filter.mask & (filter.match_ide ? id_mask : CAN_EFF_MASK)) |
             (filter.match_ide ? CAN_EFF_FLAG : 0u);
}

SocketCanBus::SocketCanBus(const std::string& interface_name)
    : SocketCanBus(interface_name, Options{}) {}

SocketCanBus::SocketCanBus(const std::string& interface_name, const Options& options)
    : interface_name_(interface_name) {
  if (interface_name.empty() || interface_name.size() >= IFNAMSIZ) {
    fail(EINVAL, interface_name,
         "interface name must have 1.." + std::to_string(IFNAMSIZ - 1) + " characters");
  }
  // Looking the interface up first gives "no such interface" rather than a socket error on a
  // machine where the name is simply wrong.
  const unsigned index = if_nametoindex(interface_name.c_str());
  if (index == 0) fail(errno, interface_name, "no such network interface (if_nametoindex)");

  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int err = errno;
    fail(err, interface_name,
         err == EAFNOSUPPORT ? "AF_CAN is not supported by this kernel (modprobe can-raw?); "
                               "socket(PF_CAN, SOCK_RAW, CAN_RAW)"
                             : "socket(PF_CAN, SOCK_RAW, CAN_RAW)");
  }
  try {
    auto set = [this, &interface_name](int level, int name, const void* value, socklen_t size,
                                       const char* what) {
      if (::setsockopt(fd_, level, name, value, size) != 0) fail(errno, interface_name, what);
    };
    const can_err_mask_t err_mask = options.error_mask & CAN_ERR_MASK;
    set(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask),
        "setsockopt(CAN_RAW_ERR_FILTER)");
    const int own = options.receive_own_frames ? 1 : 0;
    set(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof(own), "setsockopt(CAN_RAW_RECV_OWN_MSGS)");
    if (options.timestamps) {
      const int on = 1;
      set(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on), "setsockopt(SO_TIMESTAMPNS)");
    }
    const int on = 1;
    set(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on), "setsockopt(SO_RXQ_OVFL)");
    set_filters(options.filters);

    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(index);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
      const int err = errno;
      fail(err, interface_name,
           err == ENODEV ? "bind: not a CAN interface" : "bind to the CAN interface");
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

void SocketCanBus::set_filters(std::span<const CanFilter> filters) {
  std::vector<can_filter> kernel_filters;
  if (filters.empty()) {
    kernel_filters.push_back(can_filter{0, 0});  // zero filters would mean "receive nothing"
  }
  for (const CanFilter& f : filters) {
    can_filter k{};
    to_socketcan_filter(f, k.can_id, k.can_mask);
    kernel_filters.push_back(k);
  }
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, kernel_filters.data(),
                   static_cast<socklen_t>(kernel_filters.size() * sizeof(can_filter))) != 0) {
    fail(errno, interface_name_, "setsockopt(CAN_RAW_FILTER)");
  }
}

SendResult SocketCanBus::send(const CanFrame& frame) {
  if (frame.len > CAN_MAX_DLEN) return SendResult::kError;
  can_frame k{};
  k.can_id = to_socketcan_id(frame);
  k.len = frame.len;
  std::memcpy(k.data, frame.data.data(), frame.len);
  const ssize_t n = ::send(fd_, &k, sizeof(k), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof(k))) {
    ++counters_.tx_frames;
    return SendResult::kSent;
  }
  const int err = n < 0 ? errno : EIO;
  if (err == ENOBUFS || err == EAGAIN) {
    ++counters_.tx_queue_full;
    return SendResult::kQueueFull;
  }
  last_errno_ = err;
  if (err == ENETDOWN) {
    // The interface went down; a bus-off controller is reported as down by some drivers too.
    if (state_ != BusState::kBusOff) state_ = BusState::kDown;
    return state_ == BusState::kBusOff ? SendResult::kBusOff : SendResult::kError;
  }
  return SendResult::kError;
}

bool SocketCanBus::receive(CanFrame& frame) {
  for (;;) {
    can_frame k{};
    iovec iov{&k, sizeof(k)};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        last_errno_ = errno;
        if (errno == ENETDOWN) state_ = BusState::kDown;
      }
      return false;
    }
    if (n != static_cast<ssize_t>(sizeof(k))) continue;  // not a classical frame: ignore

    CanFrame got;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        got.timestamp_ns = static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
                           static_cast<std::uint64_t>(ts.tv_nsec);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        counters_.rx_overruns += drops - kernel_drops_seen_;  // unsigned wrap is intended
        kernel_drops_seen_ = drops;
      }
    }
    got.len = k.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : k.len;
    std::memcpy(got.data.data(), k.data, got.len);
    if (from_socketcan_id(k.can_id, got)) {
      handle_error_frame(got);
      continue;
    }
    if (state_ == BusState::kDown) state_ = BusState::kErrorActive;  // traffic again
    ++counters_.rx_frames;
    frame = got;
    return true;
  }
}

void SocketCanBus::handle_error_frame(const CanFrame& frame) {
  ++counters_.error_frames;
  last_error_ = decode_can_error_frame(frame);
  error_counters_.count(last_error_);
  if (last_error_.rx_overflow()) ++counters_.rx_overruns;
  state_ = bus_state_after(state_, last_error_);
}

}  // namespace antisway::drivers
