#include "daemon/app/loop_stats_json.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

namespace antisway::app {
namespace {

// Keys in the order documented in the header (nlohmann::json would sort them).
using Json = nlohmann::ordered_json;

Json histogram_json(const rt::HistogramSnapshot& h) {
  using rt::HistogramSnapshot;
  Json bins = Json::array();
  for (std::size_t b = 0; b < HistogramSnapshot::kBuckets; ++b) {
    if (h.bucket_count(b) == 0) continue;
    const std::int64_t upper =
        b == HistogramSnapshot::kOverflowBucket ? -1 : HistogramSnapshot::bucket_upper_ns(b);
    bins.push_back(Json::array({HistogramSnapshot::bucket_lower_ns(b), upper, h.bucket_count(b)}));
  }
  return {{"count", h.count()},
          {"min", h.min_ns()},
          {"p50", h.p50_ns()},
          {"p99", h.p99_ns()},
          {"p99_9", h.p999_ns()},
          {"max", h.max_ns()},
          {"mean", std::round(h.mean_ns() * 10.0) / 10.0},
          {"bins", std::move(bins)}};
}

}  // namespace

std::string loop_stats_json(const LoopStats& s) {
  const Json root = {
      {"ticks", s.ticks},
      {"overruns", s.overruns},
      {"realtime_scheduling", s.realtime_scheduling},
      {"period_ns", s.period_ns},
      {"setup_ns", s.setup_ns},
      {"first_second_max_latency_ns", s.first_second_max_latency_ns},
      {"first_second_overruns", s.first_second_overruns},
      {"later_max_latency_ns", s.later_max_latency_ns},
      {"wakeup_latency_ns", histogram_json(s.wakeup_latency)},
      {"tick_compute_ns", histogram_json(s.tick_compute)},
      {"memory",
       {{"rt_thread_minor_faults_since_settle", s.memory.rt_thread_minor_faults_since_settle},
        {"settle_ticks", s.settle_ticks},
        {"process_minor_faults", s.memory.process_minor_faults},
        {"process_major_faults", s.memory.process_major_faults},
        {"rss_bytes", s.memory.rss_bytes},
        {"locked_bytes", s.memory.locked_bytes}}}};
  return root.dump() + "\n";
}

}  // namespace antisway::app
