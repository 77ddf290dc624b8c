// The RT <-> MPC hand-over: rt::LatestMailbox (triple buffer, what the daemon uses) against
// rt::Seqlock (the baseline primitive) for the two messages the daemon exchanges, the state
// snapshot (RT -> MPC) and the plan message (MPC -> RT). Single-thread figures are the cost of
// the copies and atomics alone; the two-thread figures add the cache-line traffic of a real
// hand-over (thread 0 writes, thread 1 reads, on the other core if the scheduler allows).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <type_traits>

#include "common/rt/latest_mailbox.hpp"
#include "common/rt/seqlock.hpp"
#include "daemon/core/state_snapshot.hpp"

namespace {

using antisway::core::PlanMessage;
using antisway::core::StateSnapshot;
using antisway::rt::LatestMailbox;
using antisway::rt::Seqlock;

StateSnapshot snapshot(std::uint64_t tick) {
  StateSnapshot s;
  s.tick = tick;
  s.state = {0.1, 0.5, 0.01, -0.02};
  s.reference_mps = 1.0;
  return s;
}

PlanMessage plan(std::uint64_t tick) {
  PlanMessage m;
  m.first_tick = tick;
  m.plan.force_n = 123.0;
  m.usable = true;
  return m;
}

template <typename T>
T make(std::uint64_t tick) {
  if constexpr (std::is_same_v<T, StateSnapshot>) {
    return snapshot(tick);
  } else {
    return plan(tick);
  }
}

// A field that changes per write, so that no write can be folded away.
std::uint64_t& counter(StateSnapshot& s) { return s.tick; }
std::uint64_t& counter(PlanMessage& m) { return m.first_tick; }

template <typename T>
void BM_MailboxWrite(benchmark::State& state) {
  LatestMailbox<T> box;
  T value = make<T>(0);
  for (auto _ : state) {
    ++counter(value);
    box.write(value);
    benchmark::ClobberMemory();
  }
}

template <typename T>
void BM_SeqlockWrite(benchmark::State& state) {
  Seqlock<T> lock;
  T value = make<T>(0);
  for (auto _ : state) {
    ++counter(value);
    lock.write(value);
    benchmark::ClobberMemory();
  }
}

// Write then read in the same thread: the reader always finds a fresh value (the full copy path).
template <typename T>
void BM_MailboxWriteRead(benchmark::State& state) {
  LatestMailbox<T> box;
  T value = make<T>(0);
  T out{};
  for (auto _ : state) {
    ++counter(value);
    box.write(value);
    benchmark::DoNotOptimize(box.read(out));
    benchmark::DoNotOptimize(out);
  }
}

template <typename T>
void BM_SeqlockWriteRead(benchmark::State& state) {
  Seqlock<T> lock;
  T value = make<T>(0);
  T out{};
  for (auto _ : state) {
    ++counter(value);
    lock.write(value);
    benchmark::DoNotOptimize(lock.try_read(out));
    benchmark::DoNotOptimize(out);
  }
}

// Reading when nothing new was written: what the RT loop pays on the 23 of 24 ticks without a
// new plan. The seqlock has no notion of "new", so its reader copies every time.
template <typename T>
void BM_MailboxReadStale(benchmark::State& state) {
  LatestMailbox<T> box;
  box.write(make<T>(1));
  T out{};
  box.read(out);
  for (auto _ : state) {
    benchmark::DoNotOptimize(box.read(out));
    benchmark::DoNotOptimize(out);
  }
}

template <typename T>
void BM_SeqlockRead(benchmark::State& state) {
  Seqlock<T> lock(make<T>(1));
  T out{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(lock.try_read(out));
    benchmark::DoNotOptimize(out);
  }
}

// Two threads: thread 0 writes as fast as it can, thread 1 reads as fast as it can. Reported per
// operation of each thread (the benchmark library averages the two threads' times).
template <typename T>
void BM_MailboxTwoThreads(benchmark::State& state) {
  static LatestMailbox<T>* box = nullptr;
  if (state.thread_index() == 0) box = new LatestMailbox<T>();
  T value = make<T>(0);
  T out{};
  for (auto _ : state) {
    if (state.thread_index() == 0) {
      ++counter(value);
      box->write(value);
    } else {
      benchmark::DoNotOptimize(box->read(out));
      benchmark::DoNotOptimize(out);
    }
  }
  if (state.thread_index() == 0) {
    delete box;
    box = nullptr;
  }
}

template <typename T>
void BM_SeqlockTwoThreads(benchmark::State& state) {
  static Seqlock<T>* lock = nullptr;
  if (state.thread_index() == 0) lock = new Seqlock<T>();
  T value = make<T>(0);
  T out{};
  std::uint64_t retries = 0;
  for (auto _ : state) {
    if (state.thread_index() == 0) {
      ++counter(value);
      lock->write(value);
    } else if (!lock->try_read(out)) {
      ++retries;
    }
    benchmark::DoNotOptimize(out);
  }
  if (state.thread_index() == 1) {
    state.counters["read_retry_pct"] =
        100.0 * static_cast<double>(retries) / static_cast<double>(state.iterations());
  }
  if (state.thread_index() == 0) {
    delete lock;
    lock = nullptr;
  }
}

BENCHMARK_TEMPLATE(BM_MailboxWrite, StateSnapshot);
BENCHMARK_TEMPLATE(BM_SeqlockWrite, StateSnapshot);
BENCHMARK_TEMPLATE(BM_MailboxWriteRead, StateSnapshot);
BENCHMARK_TEMPLATE(BM_SeqlockWriteRead, StateSnapshot);
BENCHMARK_TEMPLATE(BM_MailboxReadStale, StateSnapshot);
BENCHMARK_TEMPLATE(BM_SeqlockRead, StateSnapshot);
BENCHMARK_TEMPLATE(BM_MailboxWrite, PlanMessage);
BENCHMARK_TEMPLATE(BM_SeqlockWrite, PlanMessage);
BENCHMARK_TEMPLATE(BM_MailboxWriteRead, PlanMessage);
BENCHMARK_TEMPLATE(BM_SeqlockWriteRead, PlanMessage);
BENCHMARK_TEMPLATE(BM_MailboxReadStale, PlanMessage);
BENCHMARK_TEMPLATE(BM_SeqlockRead, PlanMessage);
BENCHMARK_TEMPLATE(BM_MailboxTwoThreads, StateSnapshot)->Threads(2)->UseRealTime();
BENCHMARK_TEMPLATE(BM_SeqlockTwoThreads, StateSnapshot)->Threads(2)->UseRealTime();
BENCHMARK_TEMPLATE(BM_MailboxTwoThreads, PlanMessage)->Threads(2)->UseRealTime();
BENCHMARK_TEMPLATE(BM_SeqlockTwoThreads, PlanMessage)->Threads(2)->UseRealTime();

}  // namespace
