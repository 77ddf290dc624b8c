#pragma once
// A CAN bus on a Linux SocketCAN interface (raw socket, classical CAN frames).
//
// Non-blocking: send() and receive() never wait; poll() on fd() for POLLIN to sleep until a
// frame arrives. Error frames are enabled and consumed inside receive(): they update state(),
// counters().error_frames and error_counters(), and the newest is kept in last_error(); only data
// frames are returned. Received frames carry the kernel's receive time (SO_TIMESTAMPNS), by
// default converted to CLOCK_MONOTONIC ns, the daemon loop's clock (rx_clock.hpp: how, and what a
// step of the wall clock does to it); Options::time_base kRealtime keeps the kernel's
// CLOCK_REALTIME ns. A full transmit queue (ENOBUFS, EAGAIN) returns kQueueFull and is counted;
// the caller decides whether to drop or retry next cycle. Neither send() nor receive() allocates.
//
// States: a bus-off error frame gives kBusOff, a "restarted" error frame or a controller "back to
// error-active" status gives kErrorActive (bus_state_after); send() or receive() failing with
// ENETDOWN / ENXIO gives kDown, a data frame received while kDown gives kErrorActive again.
// recover() asks the kernel for a controller restart over rtnetlink (what `ip link set can0 type
// can restart` does; needs CAP_NET_ADMIN, and only works on a real CAN controller in bus-off
// with restart-ms 0), and while kDown first checks whether the interface is up and running again.

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "drivers/can/can_error_frame.hpp"
#include "drivers/can/can_filter.hpp"
#include "drivers/can/drain_clock.hpp"
#include "drivers/can/rx_clock.hpp"

namespace antisway::drivers {

// Opening or configuring the socket failed: the message names the interface, the step and the
// errno text, e.g. "SocketCAN 'can9': no such interface (if_nametoindex): No such device".
class SocketCanError : public std::system_error {
 public:
  SocketCanError(int errno_value, const std::string& what)
      : std::system_error(errno_value, std::generic_category(), what) {}
};

class SocketCanBus final : public CanBus {
 public:
  struct Options {
    std::vector<CanFilter> filters;                    // empty: receive every data frame
    std::uint32_t error_mask = can_error_class::kAll;  // error classes to receive
    bool timestamps = true;                            // SO_TIMESTAMPNS; false: timestamp_ns 0
    enum class TimeBase { kMonotonic, kRealtime } time_base = TimeBase::kMonotonic;
    bool receive_own_frames = false;  // CAN_RAW_RECV_OWN_MSGS
  };

  // Throws SocketCanError if the interface does not exist, AF_CAN is unsupported by the kernel,
  // or a socket option cannot be set.
  explicit SocketCanBus(const std::string& interface_name);
  SocketCanBus(const std::string& interface_name, const Options& options);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  SendResult send(const CanFrame& frame) override;
  bool receive(CanFrame& frame) override;
  BusState state() const override { return state_; }
  BusCounters counters() const override { return counters_; }
  // Non-blocking, no allocation. While kDown: the interface flags (SIOCGIFFLAGS) are checked, and
  // IFF_UP|IFF_RUNNING sets kErrorActive again ({true, ...}); IFF_UP clear is {false, ...}; up
  // without carrier (a controller in bus-off) goes on to the restart request. Otherwise: an
  // RTM_NEWLINK with IFLA_CAN_RESTART = 1 is sent and the kernel's answer read if it is there;
  // `detail` names the refusal (EOPNOTSUPP on vcan, EPERM without CAP_NET_ADMIN, EINVAL with
  // automatic restart configured, EBUSY when not bus-off). The new state arrives later as a
  // "restarted" error frame. recovery_errno() holds the errno of the last refusal (0 if none).
  RecoveryResult recover() override;

  // Replaces the receive filters (CAN_RAW_FILTER). Throws SocketCanError on failure.
  void set_filters(std::span<const CanFilter> filters);

  int fd() const { return fd_; }
  const std::string& interface_name() const { return interface_name_; }
  const CanErrorCounters& error_counters() const { return error_counters_; }
  const CanErrorFrame& last_error() const { return last_error_; }
  // errno of the last send()/receive() that failed for another reason than a full queue.
  int last_errno() const { return last_errno_; }
  int recovery_errno() const { return recovery_errno_; }
  // The realtime-to-monotonic conversion of the receive stamps: steps of the wall clock seen,
  // frames given their drain time instead (a step, or no stamp), stamps clamped to the drain time.
  const RealtimeToMonotonic& rx_clock() const { return drain_clock_.converter(); }

 private:
  void handle_error_frame(const CanFrame& frame);
  void note_errno(int err);
  RecoveryResult request_restart();

  std::string interface_name_;
  int fd_ = -1;
  BusState state_ = BusState::kErrorActive;
  BusCounters counters_{};
  CanErrorCounters error_counters_{};
  CanErrorFrame last_error_{};
  std::uint32_t kernel_drops_seen_ = 0;  // SO_RXQ_OVFL is cumulative
  int last_errno_ = 0;
  int ifindex_ = 0;
  int netlink_fd_ = -1;  // NETLINK_ROUTE, for recover(); -1 if it could not be opened
  std::uint32_t netlink_seq_ = 0;
  int recovery_errno_ = 0;
  bool monotonic_stamps_ = false;  // timestamps on, converted to CLOCK_MONOTONIC
  DrainClock drain_clock_;
};

// Conversions between CanFrame and the kernel's can_id encoding (flags in the top bits), pure so
// they can be tested without a socket.
std::uint32_t to_socketcan_id(const CanFrame& frame);
// Fills id/extended/rtr from a kernel can_id; returns true if it is an error frame, in which case
// `frame.id` holds the error class mask.
bool from_socketcan_id(std::uint32_t can_id, CanFrame& frame);
// A CanFilter in the kernel's (can_id, can_mask) encoding.
void to_socketcan_filter(const CanFilter& filter, std::uint32_t& can_id, std::uint32_t& can_mask);

// The rtnetlink request for a CAN controller restart: RTM_NEWLINK (NLM_F_REQUEST | NLM_F_ACK) for
// `ifindex` with IFLA_LINKINFO { IFLA_INFO_KIND "can", IFLA_INFO_DATA { IFLA_CAN_RESTART u32 1 } }.
// Written into `out`; returns its length (56 bytes), or 0 if `out` is too small.
std::size_t build_can_restart_request(int ifindex, std::uint32_t seq, std::span<std::uint8_t> out);
// The detail text (a string literal) for the kernel's answer to that request (0: accepted).
const char* can_restart_answer_text(int err);

}  // namespace antisway::drivers
