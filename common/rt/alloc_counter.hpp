// Heap-allocation counter for tests that check the RT loop allocates nothing.
// Hand-written: a test asserts on its own thread's count in-process; heap profilers (heaptrack,
// valgrind's massif) watch a whole process from outside and cannot fail a test.
//
// This part only holds the counters. The hooks that feed them replace the allocator and must live
// in test executables only: #include "alloc_counter_hooks.cpp" (tests/unit/) in exactly one
// translation unit of the test. Without the hooks, coverage() is kNone and nothing is counted.
// Normal builds count the whole malloc family (so C and Eigen allocations are seen too);
// sanitizer builds, whose runtimes own malloc, count the C++ operator new family only.
#pragma once

#include <cstdint>

namespace antisway::rt::alloc_counter {

enum class Coverage {
  kNone,          // no hooks in this executable
  kOperatorNew,   // every operator new / new[] (sanitizer builds)
  kMallocFamily,  // malloc, calloc, realloc, memalign, aligned_alloc, posix_memalign, and
                  // therefore operator new too
};

Coverage coverage() noexcept;
const char* coverage_name(Coverage c) noexcept;

std::uint64_t total() noexcept;        // allocations by all threads so far
std::uint64_t this_thread() noexcept;  // allocations by the calling thread so far

// Counts the calling thread's allocations from construction on, e.g. around the RT loop.
class Scope {
 public:
  Scope() noexcept : thread_start_(this_thread()), total_start_(total()) {}
  std::uint64_t allocations() const noexcept { return this_thread() - thread_start_; }
  std::uint64_t all_threads() const noexcept { return total() - total_start_; }

 private:
  std::uint64_t thread_start_;
  std::uint64_t total_start_;
};

namespace detail {
void note_allocation() noexcept;  // called by the hooks; must not allocate
void set_coverage(Coverage c) noexcept;
}  // namespace detail

}  // namespace antisway::rt::alloc_counter
