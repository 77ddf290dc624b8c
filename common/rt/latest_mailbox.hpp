// Latest-value mailbox for one writer thread and one reader thread: a triple buffer.
// Hand-written: Boost.Lockfree has queues only, and liburcu's RCU needs a fresh object per update
// and a grace period before an old one is reused: allocation or waiting on the 1 kHz path.
//
// Which primitive the daemon uses for what:
//  - State snapshot RT -> MPC and plan MPC -> RT: LatestMailbox (this file). Both sides are
//    wait-free, so the RT loop never waits on the MPC thread, whichever side it is on, and a
//    preempted MPC thread can never make the RT loop spin (a seqlock reader on the RT side could:
//    if the RT loop preempts the MPC thread in the middle of a write on the same CPU, a seqlock
//    read would retry until the writer runs again, which it cannot).
//  - Values read by several threads (loop statistics for antiswayctl, the watchdog): Seqlock
//    (seqlock.hpp), written by the RT loop (wait-free for the writer), read by any number of
//    non-RT readers that may retry.
//
// Three slots: the writer owns one ("back"), the reader owns one ("front") and the third
// ("middle") is handed over by an atomic exchange of its index. A fresh bit in the middle index
// says the writer has put a value there since the reader last took one. No slot is ever touched by
// both threads at once; the acq_rel exchanges order the slot copies.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

namespace antisway::rt {

template <typename T>
class LatestMailbox {
  static_assert(std::is_trivially_copyable_v<T>,
                "LatestMailbox<T> copies T as a plain value: T must be trivially copyable");
  static_assert(std::is_default_constructible_v<T>, "LatestMailbox<T> needs a default T");

 public:
  LatestMailbox() = default;
  LatestMailbox(const LatestMailbox&) = delete;
  LatestMailbox& operator=(const LatestMailbox&) = delete;

  // Writer side. Wait-free: one copy and one atomic exchange.
  void write(const T& value) noexcept {
    Slot& slot = slots_[back_];
    slot.value = value;
    slot.sequence = ++written_;
    const std::uint8_t previous = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = previous & kIndexMask;
    writes_.store(written_, std::memory_order_relaxed);
  }

  // Reader side. Returns true and copies the value if one was written since the last read();
  // otherwise returns false and leaves `out` untouched. Wait-free.
  bool read(T& out) noexcept {
    take_fresh();
    if (!unread_) return false;
    unread_ = false;
    out = slots_[front_].value;
    return true;
  }

  // Reader side. Copies the latest value, new or not; false (and `out` untouched) only if nothing
  // was ever written. Does not consume newness: a following read() still reports a value that
  // peek() was the first to see. Wait-free.
  bool peek(T& out) noexcept {
    take_fresh();
    if (slots_[front_].sequence == 0) return false;
    out = slots_[front_].value;
    return true;
  }

  // Reader side: the sequence number (1 for the first write) of the value the reader holds, i.e.
  // the one returned by the last read()/peek(); 0 before any. Gaps mean values were overwritten
  // before the reader looked.
  std::uint64_t reader_sequence() const noexcept { return slots_[front_].sequence; }

  // Any thread: how many values have been written so far.
  std::uint64_t writes() const noexcept { return writes_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;

  struct Slot {
    T value{};
    std::uint64_t sequence = 0;
  };

  // Swaps the reader's slot for the middle one if the writer has filled it since.
  void take_fresh() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return;
    const std::uint8_t previous = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = previous & kIndexMask;
    unread_ = true;
  }

  // Each slot on its own cache lines so the two threads do not false-share.
  struct alignas(64) PaddedSlot : Slot {};
  std::array<PaddedSlot, 3> slots_{};

  alignas(64) std::atomic<std::uint8_t> middle_{1};
  std::atomic<std::uint64_t> writes_{0};

  alignas(64) std::uint8_t back_ = 0;  // writer-owned
  std::uint64_t written_ = 0;          // writer-owned

  alignas(64) std::uint8_t front_ = 2;  // reader-owned
  bool unread_ = false;                 // reader-owned
};

}  // namespace antisway::rt
