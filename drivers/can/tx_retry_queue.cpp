#include "drivers/can/tx_retry_queue.hpp"

#include <stdexcept>

namespace antisway::drivers {

TxRetryQueue::TxRetryQueue(std::size_t capacity) : ring_(capacity) {
  if (capacity == 0) throw std::invalid_argument("TxRetryQueue: capacity must be > 0");
}

SendResult TxRetryQueue::send(CanBus& bus, const CanFrame& frame) {
  if (size_ == 0) {
    const SendResult result = bus.send(frame);
    if (result == SendResult::kSent) return result;
    if (result != SendResult::kQueueFull) {
      ++counters_.other_errors;
      return result;
    }
  }
  // Either the bus queue is full or older frames wait: this one goes behind them.
  if (size_ == ring_.size()) {
    ++counters_.dropped;
  } else {
    push(frame);
    ++counters_.queued;
  }
  return SendResult::kQueueFull;
}

std::size_t TxRetryQueue::flush(CanBus& bus) {
  std::size_t sent = 0;
  while (size_ > 0) {
    const SendResult result = bus.send(ring_[head_]);
    if (result == SendResult::kQueueFull) break;
    pop_front();
    if (result != SendResult::kSent) {
      ++counters_.other_errors;
      break;
    }
    ++sent;
    ++counters_.retried_ok;
  }
  return sent;
}

std::size_t TxRetryQueue::clear() {
  const std::size_t n = size_;
  counters_.discarded += n;
  head_ = 0;
  size_ = 0;
  return n;
}

void TxRetryQueue::push(const CanFrame& frame) {
  ring_[(head_ + size_) % ring_.size()] = frame;
  ++size_;
}

void TxRetryQueue::pop_front() {
  head_ = (head_ + 1) % ring_.size();
  --size_;
}

}  // namespace antisway::drivers
