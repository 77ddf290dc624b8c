// The allocation counter itself, and the RT building blocks' hot-path calls making no heap
// allocation.
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "common/rt/histogram.hpp"
#include "common/rt/latest_mailbox.hpp"
#include "common/rt/rt_thread.hpp"
#include "common/rt/seqlock.hpp"
#include "common/rt/spsc_queue.hpp"

namespace antisway::rt {
namespace {

namespace ac = alloc_counter;

// Keeps the compiler from eliding a new/delete pair (allowed since C++14).
template <typename T>
void escape(T* p) {
  asm volatile("" : : "g"(p) : "memory");
}

TEST(AllocCounter, CountsOperatorNewAndContainerGrowth) {
  ASSERT_NE(ac::coverage(), ac::Coverage::kNone) << "the hooks are linked into this test";
  const ac::Scope scope;
  auto* one = new int(3);
  escape(one);
  delete one;
  EXPECT_EQ(scope.allocations(), 1u);
  std::vector<double> v(100, 1.0);
  escape(v.data());
  EXPECT_EQ(scope.allocations(), 2u);
  auto* aligned = new (std::align_val_t{64}) double[4];
  escape(aligned);
  operator delete[](aligned, std::align_val_t{64});
  EXPECT_EQ(scope.allocations(), 3u);
}

TEST(AllocCounter, CountsMallocWhereTheBuildAllowsIt) {
  if (ac::coverage() != ac::Coverage::kMallocFamily) {
    GTEST_SKIP() << "sanitizer build: only operator new is counted";
  }
  const ac::Scope scope;
  void* p = std::malloc(32);
  escape(p);
  std::free(p);
  void* q = nullptr;
  ASSERT_EQ(posix_memalign(&q, 64, 128), 0);
  escape(q);
  std::free(q);
  void* r = std::aligned_alloc(64, 64);
  escape(r);
  std::free(r);
  EXPECT_EQ(scope.allocations(), 3u);
}

TEST(AllocCounter, PerThreadCountIgnoresOtherThreads) {
  const ac::Scope scope;
  std::thread other([] {
    auto p = std::make_unique<long[]>(10);
    escape(p.get());
  });
  other.join();
  const std::uint64_t here = scope.allocations();  // std::thread's own state is allocated here
  EXPECT_GT(scope.all_threads(), here) << "the other thread's allocation counts in the total";
}

struct Plan {
  double feedforward[24];
  std::int64_t stamp_ns;
};

class StillClock final : public TickClock {
 public:
  std::int64_t now = 0;
  std::int64_t now_ns() noexcept override { return now; }
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override {
    if (deadline_ns > now) now = deadline_ns;
  }
};

TEST(AllocCounter, RtHotPathsDoNotAllocate) {
  // Everything constructed up front, as the daemon does before the loop starts.
  auto mailbox = std::make_unique<LatestMailbox<Plan>>();
  auto seqlock = std::make_unique<Seqlock<Plan>>();
  auto queue = std::make_unique<SpscQueue<RtEvent, 16>>();
  auto histogram = std::make_unique<LatencyHistogram>();
  auto snapshot = std::make_unique<HistogramSnapshot>();
  StillClock clock;
  PeriodicTimer timer(1'000'000, clock);
  timer.start_at(1'000'000);
  Plan plan{};
  RtEvent event{};

  const ac::Scope scope;
  for (int tick = 0; tick < 5'000; ++tick) {
    const Tick t = timer.wait();
    clock.now += (tick % 7 == 0) ? 2'500'000 : 30'000;  // some overruns too
    histogram->record(t.latency_ns);
    plan.stamp_ns = t.deadline_ns;
    mailbox->write(plan);
    mailbox->read(plan);
    mailbox->peek(plan);
    seqlock->write(plan);
    plan = seqlock->read();
    event.code = static_cast<std::uint32_t>(tick);
    queue->push(event);  // fills up and drops: dropping must not allocate either
    if (tick % 50 == 0) queue->pop(event);
  }
  histogram->snapshot_into(*snapshot);
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_GT(queue->dropped(), 0u);
  EXPECT_GT(timer.overruns(), 0u);
  EXPECT_EQ(snapshot->count(), 5'000u);
}

}  // namespace
}  // namespace antisway::rt
