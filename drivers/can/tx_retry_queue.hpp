#pragma once
// Retrying a full transmit queue in order (fault table: "transmit queue full (ENOBUFS): the
// cycle's frames are retried in order next tick; counted").
//
// A CANopen cycle's frames must reach the bus in the order they were sent (RPDO before SYNC), so
// once one frame met a full queue every later frame waits behind it, and flush() at the start of
// the next tick resends the waiting frames oldest first. The queue is a ring of fixed capacity
// allocated in the constructor: send() and flush() never allocate and never block. When the ring
// is full the NEWEST frame (the one being sent) is dropped and counted; the waiting ones keep
// their order. Only kQueueFull is retried: kBusOff and kError are returned and counted, and the
// frame is not kept (a frame that waited through a bus-off would be stale when the bus is back).
// Not thread-safe: one owner, the RT thread.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "drivers/can/can_frame.hpp"

namespace antisway::drivers {

struct TxRetryCounters {
  std::uint64_t queued = 0;        // frames put into the queue (queue full, or behind waiting ones)
  std::uint64_t retried_ok = 0;    // queued frames that went out later through flush()
  std::uint64_t dropped = 0;       // frames refused because the queue was full (always the newest)
  std::uint64_t other_errors = 0;  // kBusOff / kError from the bus (send or flush); not queued
  std::uint64_t discarded = 0;     // queued frames thrown away by clear()
};

class TxRetryQueue {
 public:
  // Throws std::invalid_argument if capacity is 0.
  explicit TxRetryQueue(std::size_t capacity = 32);

  // Sends `frame` unless frames are already waiting; then it is queued behind them and the
  // result is kQueueFull (it did not go out yet). A kQueueFull from the bus queues the frame and
  // returns kQueueFull. If the queue has no room the frame is dropped (counters().dropped) and
  // the result is still kQueueFull. kBusOff / kError are returned, counted, not queued.
  SendResult send(CanBus& bus, const CanFrame& frame);

  // At the start of a tick: resends waiting frames oldest first and stops at the first one that
  // fails again (it stays at the head on kQueueFull; on kBusOff / kError it is removed and
  // counted in other_errors). Returns how many went out.
  std::size_t flush(CanBus& bus);

  // Throws the waiting frames away (e.g. after a bus-off, when they are stale); returns how many.
  std::size_t clear();

  std::size_t pending() const { return size_; }
  std::size_t capacity() const { return ring_.size(); }
  TxRetryCounters counters() const { return counters_; }

 private:
  void push(const CanFrame& frame);  // requires size_ < capacity
  void pop_front();

  std::vector<CanFrame> ring_;
  std::size_t head_ = 0, size_ = 0;
  TxRetryCounters counters_{};
};

}  // namespace antisway::drivers
