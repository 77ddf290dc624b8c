// Page-fault counters and the /proc/self/status parser of common/rt/process_memory: first touches
// of fresh pages are counted one minor fault each (the kernel's definition), on the touching
// thread only; VmRSS/VmLck are read from hand-written status text.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <thread>

#include "common/rt/process_memory.hpp"
#include "tests/common/sanitizer.hpp"

namespace antisway::rt {
namespace {

constexpr std::size_t kPages = 64;

// Maps kPages fresh anonymous pages (no huge pages: one fault per 4 KiB page) and touches each
// once; returns the calling thread's minor-fault growth over the touches.
std::int64_t minor_faults_of_touching_fresh_pages() {
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const std::size_t bytes = kPages * page;
  void* area = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (area == MAP_FAILED) return -1;
  madvise(area, bytes, MADV_NOHUGEPAGE);
  volatile unsigned char* p = static_cast<volatile unsigned char*>(area);
  const std::int64_t before = thread_page_faults().minor;
  for (std::size_t i = 0; i < bytes; i += page) p[i] = 1;
  const std::int64_t after = thread_page_faults().minor;
  munmap(area, bytes);
  return after - before;
}

TEST(ProcessMemory, FirstTouchOfEachFreshPageIsOneMinorFaultOfTheTouchingThread) {
  if (ANTISWAY_UNDER_SANITIZER) GTEST_SKIP() << "sanitizer build: its shadow memory faults too";
  const std::int64_t growth = minor_faults_of_touching_fresh_pages();
  ASSERT_GE(growth, 0) << "mmap failed";
  // Exactly one per page, plus at most a few for whatever else the thread touched in between.
  EXPECT_GE(growth, static_cast<std::int64_t>(kPages));
  EXPECT_LE(growth, static_cast<std::int64_t>(kPages) + 8);
}

TEST(ProcessMemory, ThreadCountsExcludeOtherThreadsButTheProcessCountIncludesThem) {
  if (ANTISWAY_UNDER_SANITIZER) GTEST_SKIP() << "sanitizer build: its shadow memory faults too";
  const std::int64_t mine_before = thread_page_faults().minor;
  const std::int64_t process_before = process_page_faults().minor;
  std::int64_t other_growth = -1;
  std::thread other([&] { other_growth = minor_faults_of_touching_fresh_pages(); });
  other.join();
  const std::int64_t mine_growth = thread_page_faults().minor - mine_before;
  const std::int64_t process_growth = process_page_faults().minor - process_before;
  ASSERT_GE(other_growth, static_cast<std::int64_t>(kPages));
  EXPECT_LT(mine_growth, static_cast<std::int64_t>(kPages));  // thread creation faults a little
  EXPECT_GE(process_growth, other_growth);
}

TEST(ProcessMemory, ParsesVmRssAndVmLckFromProcStatusText) {
  const ResidentMemory m = parse_proc_status(
      "Name:\tantiswayd\nVmPeak:\t  999999 kB\nVmLck:\t   12288 kB\nVmPin:\t       0 kB\n"
      "VmHWM:\t   14000 kB\nVmRSS:\t   13824 kB\nRssAnon:\t    9000 kB\nThreads:\t4\n");
  EXPECT_TRUE(m.known);
  EXPECT_EQ(m.rss_bytes, 13824u * 1024u);
  EXPECT_EQ(m.locked_bytes, 12288u * 1024u);
}

TEST(ProcessMemory, StatusTextWithoutVmRssIsUnknownAndPrefixKeysDoNotMatch) {
  const ResidentMemory m = parse_proc_status("VmRSSX:\t 5 kB\nVmLckd: 7 kB\nName:\tx");
  EXPECT_FALSE(m.known);
  EXPECT_EQ(m.rss_bytes, 0u);
  EXPECT_EQ(m.locked_bytes, 0u);
}

TEST(ProcessMemory, OwnProcessHasAResidentSize) {
  const ResidentMemory m = resident_memory();
  ASSERT_TRUE(m.known);
  EXPECT_GT(m.rss_bytes, 0u);
  EXPECT_LE(m.locked_bytes, m.rss_bytes);
}

}  // namespace
}  // namespace antisway::rt
