// The loop starts on time: antiswayd-sim (the production daemon's threads and memory
// locking, crane-sim on the in-process bus) reports the worst wake-up latency of its first second
// of ticks, and that must be no worse than this machine's own wake-up latency allows. The
// machine's latency: a plain periodic thread at the daemon's priority and period
// (rt::PeriodicTimer on the absolute monotonic clock, as cyclictest does) for 2 s before and 2 s
// after the daemon's run, and the daemon's own ticks after its first second (the same load
// without the start; this machine's hypervisor stalls a thread by 1-16 ms a few times a minute,
// which no start-up fix removes). The daemon used to take its time grid's origin before its
// threads had locked the process's memory: in the test VM the first tick came 0.67-1.1 s late.
// Bound: 4x the largest of those maxima, plus one period: a start-up cost (page faults, first
// writes, the MPC's first solve) would show as a late tick of that size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "common/rt/rt_thread.hpp"
#include "tests/common/sanitizer.hpp"
#include "tests/vcan/vcan_harness.hpp"  // Process, read_file

namespace antisway {
namespace {

using vcan_test::Process;
using vcan_test::read_file;

constexpr std::int64_t kPeriodNs = 1'000'000;

// The worst wake-up latency of a periodic thread at the daemon loop's priority over `seconds`.
std::int64_t machine_max_latency_ns(double seconds) {
  std::int64_t worst = 0;
  std::thread t([&] {
    rt::RtSettings s;
    s.lock_memory = false;  // process-wide; the daemon's own run is another process
    (void)rt::apply_rt_settings(s);
    rt::PeriodicTimer timer(kPeriodNs, rt::monotonic_tick_clock(), rt::OverrunPolicy::kSkipMissed);
    const auto n = static_cast<int>(seconds * 1e9 / static_cast<double>(kPeriodNs));
    for (int i = 0; i < n; ++i) worst = std::max(worst, timer.wait().latency_ns);
  });
  t.join();
  return worst;
}

// A top-level integer of loop_stats.json; -1 when it is missing or not an integer.
std::int64_t json_int(const nlohmann::json& json, const std::string& key) {
  const auto it = json.find(key);
  return it != json.end() && it->is_number_integer() ? it->get<std::int64_t>() : -1;
}

TEST(DaemonStartOnTime, NoTickOfTheFirstSecondLaterThanTheMachinesOwnLatencyAllows) {
  if (ANTISWAY_UNDER_SANITIZER) GTEST_SKIP() << "timing under a sanitizer's slowdown";
  const std::string dir = std::string(ANTISWAY_BINARY_DIR) + "/tests/work/start_on_time";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::int64_t before_ns = machine_max_latency_ns(2.0);
  Process daemon(
      {std::string(ANTISWAY_BINARY_DIR) + "/tools/antiswayd-sim", "--config",
       std::string(ANTISWAY_SOURCE_DIR) + "/config/sim/daemon-sim.yaml", "--duration", "4",
       "--control-socket", dir + "/antiswayd.sock", "--out", dir + "/out"},
      dir + "/antiswayd.log");
  ASSERT_EQ(daemon.wait(120'000), 0) << read_file(dir + "/antiswayd.log");
  const std::int64_t after_ns = machine_max_latency_ns(2.0);

  const nlohmann::json stats = nlohmann::json::parse(read_file(dir + "/out/loop_stats.json"));
  const std::int64_t first_second_ns = json_int(stats, "first_second_max_latency_ns");
  const std::int64_t setup_ns = json_int(stats, "setup_ns");
  ASSERT_GE(first_second_ns, 0) << stats;
  ASSERT_GE(setup_ns, 0) << stats;
  const std::int64_t later_ns = json_int(stats, "later_max_latency_ns");
  ASSERT_GE(later_ns, 0) << stats;
  const std::int64_t machine_ns = std::max({before_ns, after_ns, later_ns});
  const std::int64_t bound_ns = 4 * machine_ns + kPeriodNs;
  std::printf(
      "machine's max wake-up latency %.3f / %.3f ms (before / after), the daemon's after "
      "its first second %.3f ms; daemon's set-up %.1f ms, first second's max %.3f ms, "
      "%lld overruns; bound %.3f ms\n",
      before_ns * 1e-6, after_ns * 1e-6, later_ns * 1e-6, setup_ns * 1e-6, first_second_ns * 1e-6,
      static_cast<long long>(json_int(stats, "first_second_overruns")), bound_ns * 1e-6);
  EXPECT_LE(first_second_ns, bound_ns);
}

}  // namespace
}  // namespace antisway
