// Page faults and resident memory of this process, for the claim that the RT loop takes no page
// faults once it has settled (memory locked, stacks pre-faulted) and for reporting the RSS.
//
// The fault counters are one getrusage() each: a system call, no allocation, safe to call from
// the RT thread (sparingly). resident_memory() reads /proc/self/status and allocates: not for the
// RT thread.
#pragma once

#include <cstdint>
#include <string_view>

namespace antisway::rt {

struct PageFaults {
  std::int64_t minor = 0;  // served without I/O (first touch of a page, copy-on-write, ...)
  std::int64_t major = 0;  // needed I/O
};

// getrusage(RUSAGE_THREAD): the calling thread's own faults since it started. Zero on failure.
PageFaults thread_page_faults() noexcept;
// getrusage(RUSAGE_SELF): the whole process's faults since it started. Zero on failure.
PageFaults process_page_faults() noexcept;

struct ResidentMemory {
  bool known = false;              // false: /proc/self/status unreadable or without VmRSS
  std::uint64_t rss_bytes = 0;     // VmRSS
  std::uint64_t locked_bytes = 0;  // VmLck
};

// Reads VmRSS and VmLck from /proc/self/status.
ResidentMemory resident_memory();
// The parser behind it, for the text of a /proc/<pid>/status file ("VmRSS:\t  1234 kB" lines).
ResidentMemory parse_proc_status(std::string_view text);

}  // namespace antisway::rt
