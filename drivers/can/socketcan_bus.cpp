#include "drivers/can/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/netlink.h>
#include <linux/can/raw.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>

namespace antisway::drivers {

namespace {

[[noreturn]] void fail(int err, const std::string& interface_name, const std::string& step) {
  throw SocketCanError(err, "SocketCAN '" + interface_name + "': " + step);
}

// Writes an rtattr header at `offset` of `buf`; returns the offset of its payload.
std::size_t put_attr(std::uint8_t* buf, std::size_t offset, std::uint16_t type,
                     std::uint16_t length) {
  rtattr a{};
  a.rta_len = length;
  a.rta_type = type;
  std::memcpy(buf + offset, &a, sizeof(a));
  return offset + RTA_LENGTH(0);
}

}  // namespace

std::size_t build_can_restart_request(int ifindex, std::uint32_t seq, std::span<std::uint8_t> out) {
  static constexpr char kKind[] = "can";
  constexpr std::uint16_t kKindLength = RTA_LENGTH(sizeof(kKind));
  constexpr std::uint16_t kRestartLength = RTA_LENGTH(sizeof(std::uint32_t));
  constexpr std::uint16_t kDataLength = RTA_LENGTH(RTA_ALIGN(kRestartLength));
  constexpr std::uint16_t kLinkInfoLength =
      RTA_LENGTH(RTA_ALIGN(kKindLength) + RTA_ALIGN(kDataLength));
  constexpr std::size_t kTotal = NLMSG_LENGTH(sizeof(ifinfomsg)) + RTA_ALIGN(kLinkInfoLength);
  if (out.size() < kTotal) return 0;
  std::uint8_t* buf = out.data();
  std::memset(buf, 0, kTotal);

  nlmsghdr header{};
  header.nlmsg_len = kTotal;
  header.nlmsg_type = RTM_NEWLINK;
  header.nlmsg_flags = NLM_F_REQUEST | NLM_F_ACK;
  header.nlmsg_seq = seq;
  std::memcpy(buf, &header, sizeof(header));
  ifinfomsg link{};
  link.ifi_family = AF_UNSPEC;
  link.ifi_index = ifindex;
  std::memcpy(buf + NLMSG_LENGTH(0), &link, sizeof(link));

  std::size_t at = put_attr(buf, NLMSG_LENGTH(sizeof(ifinfomsg)), IFLA_LINKINFO, kLinkInfoLength);
  std::memcpy(buf + put_attr(buf, at, IFLA_INFO_KIND, kKindLength), kKind, sizeof(kKind));
  at += RTA_ALIGN(kKindLength);
  const std::size_t data = put_attr(buf, at, IFLA_INFO_DATA, kDataLength);
  const std::uint32_t restart = 1;
  std::memcpy(buf + put_attr(buf, data, IFLA_CAN_RESTART, kRestartLength), &restart,
              sizeof(restart));
  return kTotal;
}

const char* can_restart_answer_text(int err) {
  switch (err) {
    case 0:
      return "controller restart requested (IFLA_CAN_RESTART accepted)";
    case EOPNOTSUPP:
      return "controller restart refused: EOPNOTSUPP (no CAN controller behind the interface, "
             "e.g. vcan, or the can-dev link type is not loaded)";
    case EINVAL:
      return "controller restart refused: EINVAL (automatic restart, restart-ms, is configured, "
             "or the interface does not take CAN link parameters)";
    case EPERM:
      return "controller restart refused: EPERM (needs CAP_NET_ADMIN)";
    case EBUSY:
      return "controller restart refused: EBUSY (the controller is not bus-off)";
    case ENODEV:
      return "controller restart refused: ENODEV (the interface is gone)";
    default:
      return "controller restart refused by the kernel (errno in recovery_errno())";
  }
}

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
  ifindex_ = static_cast<int>(index);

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
      monotonic_stamps_ = options.time_base == Options::TimeBase::kMonotonic;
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
  // Only recover() needs it: a bus without it still works, and recover() says why it cannot.
  netlink_fd_ = ::socket(AF_NETLINK, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, NETLINK_ROUTE);
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
  if (netlink_fd_ >= 0) ::close(netlink_fd_);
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
  const bool was_bus_off = state_ == BusState::kBusOff;
  note_errno(err);
  // A bus-off controller whose interface is then set down still reports kBusOff to the caller.
  if (state_ == BusState::kDown && was_bus_off) return SendResult::kBusOff;
  return SendResult::kError;
}

void SocketCanBus::note_errno(int err) {
  last_errno_ = err;
  // ENETDOWN: the interface is down; ENXIO: it is gone (the socket's ifindex no longer exists).
  if (err == ENETDOWN || err == ENXIO) state_ = BusState::kDown;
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
      const int err = errno;
      if (err != EAGAIN && err != EWOULDBLOCK && err != EINTR) note_errno(err);
      if (monotonic_stamps_ && (err == EAGAIN || err == EWOULDBLOCK)) drain_clock_.queue_empty();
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
    if (monotonic_stamps_) {
      // drain_clock.hpp: when the clocks are read (not per frame: ~10 us a read in the test VM).
      got.timestamp_ns = static_cast<std::uint64_t>(
          drain_clock_.frame(static_cast<std::int64_t>(got.timestamp_ns)));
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

RecoveryResult SocketCanBus::recover() {
  if (state_ == BusState::kDown) {
    ifreq request{};
    std::memcpy(request.ifr_name, interface_name_.c_str(), interface_name_.size());
    if (::ioctl(fd_, SIOCGIFFLAGS, &request) != 0) {
      recovery_errno_ = errno;
      return {false, recovery_errno_ == ENODEV
                         ? "interface is gone (SIOCGIFFLAGS: ENODEV)"
                         : "cannot read the interface flags (SIOCGIFFLAGS failed)"};
    }
    const unsigned flags = static_cast<unsigned short>(request.ifr_flags);
    if ((flags & IFF_UP) == 0) {
      recovery_errno_ = ENETDOWN;
      return {false, "interface is down (IFF_UP clear): waiting for it to be set up"};
    }
    if ((flags & IFF_RUNNING) != 0) {
      recovery_errno_ = 0;
      state_ = BusState::kErrorActive;
      return {true, "interface is up and running again (IFF_UP|IFF_RUNNING): error-active"};
    }
    // Up without carrier: what a controller left in bus-off looks like. Ask for a restart.
  }
  return request_restart();
}

RecoveryResult SocketCanBus::request_restart() {
  if (netlink_fd_ < 0) {
    recovery_errno_ = EBADF;
    return {false, "no rtnetlink socket (it could not be opened at start-up)"};
  }
  alignas(nlmsghdr) std::array<std::uint8_t, 512> answer{};
  // Answers to earlier requests that were not read then.
  while (::recv(netlink_fd_, answer.data(), answer.size(), MSG_DONTWAIT) > 0) {
  }
  alignas(nlmsghdr) std::array<std::uint8_t, 64> request{};
  const std::size_t length = build_can_restart_request(ifindex_, ++netlink_seq_, request);
  sockaddr_nl kernel{};
  kernel.nl_family = AF_NETLINK;
  if (::sendto(netlink_fd_, request.data(), length, MSG_DONTWAIT,
               reinterpret_cast<const sockaddr*>(&kernel), sizeof(kernel)) < 0) {
    recovery_errno_ = errno;
    return {false, "sending the restart request failed (rtnetlink sendto)"};
  }
  // rtnetlink handles a request inside sendto(), so its answer is normally queued already.
  const ssize_t n = ::recv(netlink_fd_, answer.data(), answer.size(), MSG_DONTWAIT);
  std::size_t at = 0;
  while (n > 0 && at + sizeof(nlmsghdr) <= static_cast<std::size_t>(n)) {
    nlmsghdr header{};
    std::memcpy(&header, answer.data() + at, sizeof(header));
    if (header.nlmsg_len < sizeof(nlmsghdr)) break;
    if (header.nlmsg_type == NLMSG_ERROR && header.nlmsg_seq == netlink_seq_ &&
        at + NLMSG_LENGTH(sizeof(int)) <= static_cast<std::size_t>(n)) {
      int error = 0;  // nlmsgerr.error: 0 is the ACK, else -errno
      std::memcpy(&error, answer.data() + at + NLMSG_LENGTH(0), sizeof(error));
      recovery_errno_ = -error;
      return {error == 0, can_restart_answer_text(-error)};
    }
    at += NLMSG_ALIGN(header.nlmsg_len);
  }
  recovery_errno_ = 0;
  return {true, "controller restart requested, no answer from the kernel yet"};
}

void SocketCanBus::handle_error_frame(const CanFrame& frame) {
  ++counters_.error_frames;
  last_error_ = decode_can_error_frame(frame);
  error_counters_.count(last_error_);
  if (last_error_.rx_overflow()) ++counters_.rx_overruns;
  state_ = bus_state_after(state_, last_error_);
}

}  // namespace antisway::drivers
