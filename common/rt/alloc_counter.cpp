#include "common/rt/alloc_counter.hpp"

#include <atomic>

namespace antisway::rt::alloc_counter {
namespace {

std::atomic<std::uint64_t> g_total{0};
std::atomic<Coverage> g_coverage{Coverage::kNone};
// Static TLS with constant initialisation: reading it inside malloc can neither allocate nor
// recurse.
constinit thread_local std::uint64_t t_thread __attribute__((tls_model("initial-exec"))) = 0;

}  // namespace

Coverage coverage() noexcept { return g_coverage.load(std::memory_order_relaxed); }

const char* coverage_name(Coverage c) noexcept {
  switch (c) {
    case Coverage::kOperatorNew:
      return "operator new";
    case Coverage::kMallocFamily:
      return "malloc family";
    case Coverage::kNone:
      break;
  }
  return "none";
}

std::uint64_t total() noexcept { return g_total.load(std::memory_order_relaxed); }
std::uint64_t this_thread() noexcept { return t_thread; }

namespace detail {
void note_allocation() noexcept {
  g_total.fetch_add(1, std::memory_order_relaxed);
  ++t_thread;
}
void set_coverage(Coverage c) noexcept { g_coverage.store(c, std::memory_order_relaxed); }
}  // namespace detail

}  // namespace antisway::rt::alloc_counter
