// loop_stats.json: the exact text for hand-picked figures (bins, percentiles and mean worked out
// from the histogram's bucket rules by hand), as tools/perf/rt_compare.py reads it.
#include <gtest/gtest.h>

#include <string>

#include "common/rt/histogram.hpp"
#include "daemon/app/loop_stats_json.hpp"

namespace antisway::app {
namespace {

TEST(LoopStatsJson, ExactTextForHandPickedFigures) {
  rt::LatencyHistogram wakeup;
  wakeup.record(5'500);        // [5 us, 6 us)
  wakeup.record(5'900);        // same bucket
  wakeup.record(150'000'000);  // past 100 ms: the overflow bin
  rt::LatencyHistogram compute;
  compute.record(1'234'567);  // [1.23 ms, 1.24 ms): a 10 us bucket

  LoopStats s;
  s.ticks = 3;
  s.overruns = 1;
  s.realtime_scheduling = true;
  s.period_ns = 1'000'000;
  s.setup_ns = 250'000;
  s.first_second_max_latency_ns = 150'000'000;
  s.first_second_overruns = 1;
  s.later_max_latency_ns = 0;
  s.wakeup_latency = wakeup.snapshot();
  s.tick_compute = compute.snapshot();
  s.memory.rt_thread_minor_faults_since_settle = -1;
  s.memory.process_minor_faults = 4321;
  s.memory.process_major_faults = 2;
  s.memory.rss_bytes = 14155776;
  s.memory.locked_bytes = 12582912;
  s.settle_ticks = 1000;

  // p50: rank 2 of 3 is in [5 us, 6 us), reported as its upper bound; p99 and p99.9: rank 3, the
  // overflow bin, clamped to the exact max (as is every percentile of the one compute time).
  // Mean (5500 + 5900 + 150e6) / 3 = 50003800.0.
  const std::string expected =
      R"({"ticks":3,"overruns":1,"realtime_scheduling":true,"period_ns":1000000,)"
      R"("setup_ns":250000,"first_second_max_latency_ns":150000000,"first_second_overruns":1,)"
      R"("later_max_latency_ns":0,)"
      R"("wakeup_latency_ns":{"count":3,"min":5500,"p50":6000,"p99":150000000,)"
      R"("p99_9":150000000,"max":150000000,"mean":50003800.0,)"
      R"("bins":[[5000,6000,2],[100000000,-1,1]]},)"
      R"("tick_compute_ns":{"count":1,"min":1234567,"p50":1234567,"p99":1234567,)"
      R"("p99_9":1234567,"max":1234567,"mean":1234567.0,"bins":[[1230000,1240000,1]]},)"
      R"("memory":{"rt_thread_minor_faults_since_settle":-1,"settle_ticks":1000,)"
      R"("process_minor_faults":4321,"process_major_faults":2,"rss_bytes":14155776,)"
      R"("locked_bytes":12582912}})"
      "\n";
  EXPECT_EQ(loop_stats_json(s), expected);
}

}  // namespace
}  // namespace antisway::app
