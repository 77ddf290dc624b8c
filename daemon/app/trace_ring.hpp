#pragma once
// The last few minutes of trace rows for `antiswayctl trace`: written by the RT loop once per
// tick, read by the control socket's thread. Wait-free for the writer (release stores of each
// field, then the row count with release). A reader copies the rows it wants (acquire loads) and
// then re-reads the count and drops the rows the writer may have overwritten meanwhile, so it
// never returns a torn row. The acquire loads order that re-read after the copies (no fence, which
// ThreadSanitizer does not model); reading a field the writer is rewriting makes the count the
// writer published before it visible. On x86 these are plain moves.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "daemon/ctl/trace_csv.hpp"

namespace antisway::app {

class TraceRing {
 public:
  // Throws std::invalid_argument for a capacity below 2.
  explicit TraceRing(std::size_t capacity) : slots_(capacity) {
    if (capacity < 2) throw std::invalid_argument("trace ring: capacity must be at least 2 rows");
  }
  TraceRing(const TraceRing&) = delete;
  TraceRing& operator=(const TraceRing&) = delete;

  // Writer thread only. No allocation, no lock.
  void push(const ctl::TraceRow& row) noexcept {
    const std::uint64_t n = written_.load(std::memory_order_relaxed);
    Slot& s = slots_[n % slots_.size()];
    const std::array<double, kFields> v{
        row.t_s,       row.w_mps,           row.payload_vel_mps, row.cart_pos_m, row.cart_vel_mps,
        row.theta_rad, row.theta_dot_radps, row.force_N,         row.force_ff_N, row.disturbance_N};
    for (std::size_t i = 0; i < kFields; ++i) s.v[i].store(v[i], std::memory_order_release);
    written_.store(n + 1, std::memory_order_release);
  }

  // Any thread: up to `max_rows` of the newest rows, oldest first.
  std::vector<ctl::TraceRow> newest(std::size_t max_rows) const {
    const std::uint64_t end = written_.load(std::memory_order_acquire);
    std::uint64_t count = end < max_rows ? end : max_rows;
    if (count > slots_.size() - 1) count = slots_.size() - 1;
    const std::uint64_t begin = end - count;
    std::vector<ctl::TraceRow> out;
    out.reserve(count);
    for (std::uint64_t i = begin; i < end; ++i) {
      const Slot& s = slots_[i % slots_.size()];
      std::array<double, kFields> v{};
      for (std::size_t k = 0; k < kFields; ++k) v[k] = s.v[k].load(std::memory_order_acquire);
      out.push_back({v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]});
    }
    // The writer at index `now` may be overwriting row `now - capacity`: rows up to it are unsafe.
    const std::uint64_t now = written_.load(std::memory_order_acquire);
    const std::uint64_t first_safe = now >= slots_.size() ? now - slots_.size() + 1 : 0;
    if (first_safe > begin) {
      const std::uint64_t drop = first_safe - begin < out.size() ? first_safe - begin : out.size();
      out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(drop));
    }
    return out;
  }

  std::uint64_t rows_written() const noexcept { return written_.load(std::memory_order_relaxed); }
  std::size_t capacity() const noexcept { return slots_.size(); }

 private:
  static constexpr std::size_t kFields = 10;
  struct Slot {
    std::array<std::atomic<double>, kFields> v{};
  };
  std::vector<Slot> slots_;
  std::atomic<std::uint64_t> written_{0};
};

}  // namespace antisway::app
