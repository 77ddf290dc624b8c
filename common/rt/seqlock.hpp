// Seqlock: one writer, any number of readers, for a small trivially copyable T.
// Hand-written: Concurrency Kit's ck_sequence (libck-dev) copies the value with plain loads and
// fences, a data race under the C++ memory model that ThreadSanitizer reports; this one does not.
//
// The writer is wait-free; a reader retries while a write is in progress, so readers must not be
// threads that can preempt the writer on its CPU (see latest_mailbox.hpp for which primitive the
// daemon uses where). The value is stored as std::atomic words, so concurrent reads
// and writes are not a data race under the C++ memory model (and ThreadSanitizer agrees):
//  - write: sequence := odd (relaxed), then each word with a release store, then
//    sequence := even (release).
//  - read: sequence (acquire), words (acquire), sequence again; accept if unchanged and even.
// A word read with acquire from the write's release store makes the odd sequence store visible to
// the second sequence load, so any word from a newer write changes the sequence seen; the first
// acquire load of an even sequence makes all words of that write visible. No fences are needed
// (GCC's ThreadSanitizer does not model std::atomic_thread_fence).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace antisway::rt {

template <typename T>
class Seqlock {
  static_assert(std::is_trivially_copyable_v<T>,
                "Seqlock<T> copies T word by word: T must be trivially copyable");
  static_assert(std::is_default_constructible_v<T>, "Seqlock<T> needs a default T");

 public:
  Seqlock() noexcept { store_words(T{}, std::memory_order_relaxed); }
  explicit Seqlock(const T& initial) noexcept { store_words(initial, std::memory_order_relaxed); }
  Seqlock(const Seqlock&) = delete;
  Seqlock& operator=(const Seqlock&) = delete;

  // Writer side only (one thread). Wait-free.
  void write(const T& value) noexcept {
    const std::uint64_t s = sequence_.load(std::memory_order_relaxed);
    sequence_.store(s + 1, std::memory_order_relaxed);
    store_words(value, std::memory_order_release);
    sequence_.store(s + 2, std::memory_order_release);
  }

  // One attempt: true and `out` set if no write overlapped it; otherwise false, `out` untouched.
  bool try_read(T& out) const noexcept {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if (before & 1) return false;
    std::array<std::uint64_t, kWords> copy;
    for (std::size_t i = 0; i < kWords; ++i) copy[i] = words_[i].load(std::memory_order_acquire);
    if (sequence_.load(std::memory_order_relaxed) != before) return false;
    std::memcpy(static_cast<void*>(&out), copy.data(), sizeof(T));
    return true;
  }

  // Retries until a consistent copy is read. Lock-free, not wait-free: a reader on the writer's CPU
  // with higher priority than the writer would spin forever.
  T read() const noexcept {
    T out;
    while (!try_read(out)) {
    }
    return out;
  }

  // Number of completed writes (any thread).
  std::uint64_t writes() const noexcept { return sequence_.load(std::memory_order_acquire) / 2; }

 private:
  static constexpr std::size_t kWords =
      (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

  void store_words(const T& value, std::memory_order order) noexcept {
    std::array<std::uint64_t, kWords> copy{};
    std::memcpy(copy.data(), static_cast<const void*>(&value), sizeof(T));
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(copy[i], order);
  }

  alignas(64) std::atomic<std::uint64_t> sequence_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_;
};

}  // namespace antisway::rt
