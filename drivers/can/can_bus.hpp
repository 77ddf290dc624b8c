#pragma once
// CONTRACT (written before the implementation; the implementer may extend, not break, it).

#include <cstdint>

#include "drivers/can/can_frame.hpp"

namespace antisway::drivers {

enum class SendResult { kSent, kQueueFull, kBusOff, kError };
enum class BusState { kErrorActive, kErrorWarning, kErrorPassive, kBusOff, kDown };

struct BusCounters {
  std::uint64_t tx_frames = 0, rx_frames = 0;
  std::uint64_t tx_queue_full = 0;   // ENOBUFS / EAGAIN on send
  std::uint64_t error_frames = 0;
  std::uint64_t rx_overruns = 0;
};

// The outcome of CanBus::recover(). `detail` is a string literal (recover() runs on the RT thread
// and must not allocate), e.g. "controller restart requested (IFLA_CAN_RESTART)".
struct RecoveryResult {
  bool requested;      // a recovery was started (or the bus was found usable again)
  const char* detail;  // what was done or why not
};

// A CAN interface. Non-blocking: send() and receive() never wait. Implementations:
// SocketCanBus (Linux raw socket) and the in-process bus for tests.
class CanBus {
 public:
  virtual ~CanBus() = default;
  virtual SendResult send(const CanFrame& frame) = 0;
  // Returns true and fills `frame` if a frame was waiting; false if none.
  virtual bool receive(CanFrame& frame) = 0;
  virtual BusState state() const = 0;
  virtual BusCounters counters() const = 0;
  // Tries to bring a bus-off or down bus back (a controller restart); non-blocking, does not
  // allocate. The result shows in state() later (a "restarted" error frame, traffic again).
  virtual RecoveryResult recover() { return {false, "recovery not supported"}; }
};

}  // namespace antisway::drivers
