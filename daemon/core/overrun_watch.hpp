#pragma once
// "RT loop overruns: counted; a configured burst within a window is a fault": `count` late
// ticks within `window_s` (the newest minus the count-th newest) trip the watch, once. Sporadic
// late ticks (a cache-cold page, an interrupt storm) are only counted; a loop that keeps
// missing its period is not trusted with the crane. Pure: no clock, no allocation after
// construction.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace antisway::core {

class OverrunWatch {
 public:
  // count 0 = never trips. Throws std::invalid_argument for a non-positive window.
  OverrunWatch(int count, double window_s);

  // One late tick at now_ns; true exactly once, on the overrun that completes the burst.
  bool note(std::int64_t now_ns);

  std::uint64_t overruns() const { return overruns_; }
  bool tripped() const { return tripped_; }

 private:
  std::vector<std::int64_t> times_;  // the last `count` overrun times, a ring
  std::int64_t window_ns_;
  std::uint64_t overruns_ = 0;
  bool tripped_ = false;
};

}  // namespace antisway::core
