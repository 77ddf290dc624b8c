// Bounded single-producer/single-consumer queue for RT events (RT loop -> logging thread).
// A thin wrapper over Boost.Lockfree's spsc_queue (the library does the work; the wrapper adds the
// drop count) with compile-time capacity: the ring lives inside the object, so push() never
// allocates, never blocks, and is wait-free. A push into a full queue drops the new item and
// counts it, because the RT loop must not wait for the logger.
#pragma once

#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace antisway::rt {

// One event from the RT loop: what happened (code, defined by the daemon), when (monotonic ns) and
// two numbers whose meaning depends on the code (e.g. measured and allowed time).
struct RtEvent {
  std::int64_t time_ns = 0;
  std::uint32_t code = 0;
  double value_a = 0.0;
  double value_b = 0.0;
};
static_assert(std::is_trivially_copyable_v<RtEvent>);

template <typename T, std::size_t Capacity>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>,
                "SpscQueue<T> is for plain RT records: T must be trivially copyable");
  static_assert(Capacity >= 1, "SpscQueue needs a capacity of at least one item");

 public:
  static constexpr std::size_t kCapacity = Capacity;

  SpscQueue() = default;
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  // Producer side only. False (and the drop counted) if the queue is full.
  bool push(const T& item) noexcept {
    if (queue_.push(item)) return true;
    dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return false;
  }

  // Consumer side only. False if empty.
  bool pop(T& out) noexcept { return queue_.pop(out); }

  // Consumer side only: hands every queued item to `f` in order; returns how many.
  template <typename F>
  std::size_t drain(F&& f) {
    return queue_.consume_all(f);
  }

  // Items pushed into a full queue and lost so far (any thread; written by the producer only).
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

  // Consumer side only: items ready to pop.
  std::size_t size() const noexcept { return queue_.read_available(); }

 private:
  boost::lockfree::spsc_queue<T, boost::lockfree::capacity<Capacity>> queue_;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace antisway::rt
