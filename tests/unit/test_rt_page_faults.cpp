// The RT loop takes no page faults once it has settled: a thread set up like the daemon's loop
// (mlockall, pre-faulted stack) runs a few thousand PeriodicTimer ticks whose body uses its stack
// and a pre-allocated buffer; its own minor-fault count (getrusage RUSAGE_THREAD) must not grow
// after the settle point. A count, not a time. The counter itself is checked against the truth
// that a first touch of a fresh page is one minor fault (tests/unit/test_process_memory.cpp).
#include <gtest/gtest.h>
#include <sys/mman.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "common/rt/process_memory.hpp"
#include "common/rt/rt_thread.hpp"
#include "tests/common/sanitizer.hpp"

namespace antisway::rt {
namespace {

constexpr std::uint64_t kSettleTicks = 1000;  // as the daemon's loop (DaemonThreads)
constexpr std::uint64_t kTicks = 4000;
constexpr std::int64_t kPeriodNs = 200'000;  // 0.8 s in all
constexpr std::size_t kBufferBytes = 1 << 20;
constexpr std::size_t kStackBytes = 32 * 1024;  // well inside the 256 KiB pre-fault

struct LoopResult {
  bool memory_locked = false;
  std::string setup_warnings;
  std::int64_t faults_at_settle = -1;
  std::int64_t faults_at_end = -1;
  std::uint64_t ticks = 0;
  std::uint64_t checksum = 0;
};

// A tick's body: writes a stack frame of kStackBytes and a slice of the buffer, reads both back.
[[gnu::noinline]] std::uint64_t tick_body(std::vector<std::uint8_t>& buffer, std::uint64_t tick) {
  volatile std::uint8_t frame[kStackBytes];
  for (std::size_t i = 0; i < kStackBytes; i += 512) frame[i] = static_cast<std::uint8_t>(tick + i);
  const std::size_t slice = 64 * 1024;
  const std::size_t begin = (tick * slice) % buffer.size();
  for (std::size_t i = begin; i < begin + slice; i += 256) buffer[i] = static_cast<std::uint8_t>(i);
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < kStackBytes; i += 512) sum += frame[i];
  for (std::size_t i = begin; i < begin + slice; i += 4096) sum += buffer[i];
  return sum;
}

void run_loop(std::vector<std::uint8_t>& buffer, LoopResult& result) {
  RtSettings settings;
  settings.lock_memory = true;
  settings.prefault_stack_kib = 256;
  settings.fifo_priority = 0;  // the fault count does not depend on the scheduling class
  settings.timer_slack_ns = 0;
  const RtSetupReport report = apply_rt_settings(settings);
  result.memory_locked = report.memory_locked;
  result.setup_warnings = report.one_line();
  if (!report.memory_locked) return;

  PeriodicTimer timer(kPeriodNs, monotonic_tick_clock());
  while (result.ticks < kTicks) {
    const Tick t = timer.wait();
    result.checksum += tick_body(buffer, t.index);
    ++result.ticks;
    if (result.ticks == kSettleTicks) result.faults_at_settle = thread_page_faults().minor;
  }
  result.faults_at_end = thread_page_faults().minor;
}

TEST(RtPageFaults, SettledLoopWithLockedMemoryTakesNoMinorFaults) {
  if (ANTISWAY_UNDER_SANITIZER) {
    GTEST_SKIP() << "sanitizer build: mlockall would try to lock the sanitizer's shadow memory";
  }
  std::vector<std::uint8_t> buffer(kBufferBytes, 0);  // allocated (and touched) before the loop
  LoopResult result;
  std::thread loop([&] { run_loop(buffer, result); });
  loop.join();
  munlockall();  // MCL_FUTURE would otherwise lock every later allocation of this process
  if (!result.memory_locked) {
    GTEST_SKIP() << "mlockall not permitted here (" << result.setup_warnings
                 << "): raise RLIMIT_MEMLOCK or run with CAP_IPC_LOCK";
  }
  ASSERT_EQ(result.ticks, kTicks);
  ASSERT_GE(result.faults_at_settle, 0);
  EXPECT_EQ(result.faults_at_end - result.faults_at_settle, 0)
      << "the RT thread took minor page faults after tick " << kSettleTicks;
  EXPECT_GT(result.checksum, 0u);  // keeps the body's work observable
}

}  // namespace
}  // namespace antisway::rt
