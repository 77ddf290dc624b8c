// loop_stats.json: the RT loop's figures after a run (antiswayd --out, antiswayd-sim --out), read
// by tools/perf/rt_compare.py and tests/integration/test_daemon_start_on_time.cpp. Written once,
// after the threads have joined: off the RT path.
#pragma once

#include <cstdint>
#include <string>

#include "common/rt/histogram.hpp"
#include "daemon/ctl/status.hpp"

namespace antisway::app {

struct LoopStats {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  bool realtime_scheduling = false;  // SCHED_FIFO was granted
  std::int64_t period_ns = 0;
  std::int64_t setup_ns = 0;  // start-up work before the first deadline
  std::int64_t first_second_max_latency_ns = 0;
  std::uint64_t first_second_overruns = 0;
  std::int64_t later_max_latency_ns = 0;
  rt::HistogramSnapshot wakeup_latency;
  rt::HistogramSnapshot tick_compute;
  ctl::MemoryStatistics memory;
  std::uint64_t settle_ticks = 0;  // ticks after which the loop counts as settled
};

// One JSON object and a newline:
// {"ticks":N,"overruns":N,"realtime_scheduling":B,"period_ns":N,"setup_ns":N,
//  "first_second_max_latency_ns":N,"first_second_overruns":N,"later_max_latency_ns":N,
//  "wakeup_latency_ns":HISTOGRAM,"tick_compute_ns":HISTOGRAM,
//  "memory":{"rt_thread_minor_faults_since_settle":N,"settle_ticks":N,"process_minor_faults":N,
//            "process_major_faults":N,"rss_bytes":N,"locked_bytes":N}}
// HISTOGRAM: {"count":N,"min":N,"p50":N,"p99":N,"p99_9":N,"max":N,"mean":X (0.1 ns),
//             "bins":[[lower_ns,upper_ns,count],...]}, non-empty bins only; the overflow bin's
//             upper bound is -1.
std::string loop_stats_json(const LoopStats& stats);

}  // namespace antisway::app
