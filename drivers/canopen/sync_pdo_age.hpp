#pragma once
// Staleness of a synchronous PDO (transmission type 1: the device answers every SYNC) judged on
// the SYNCs the master sent, not on wall time alone. A device can only answer a SYNC it was sent:
// when the master's loop stalls for 30 ms it sends no SYNC, the inclinometer has nothing to answer
// and its last value is as fresh as the bus lets it be. Judged on wall time, that stall would call
// a healthy sensor stale and take the sway feedback away for the rest of the run.
//
// Stale = the value is older than stale_after_ns AND more than stale_after_ns / sync_period_ns
// SYNCs (at least one) went out since it arrived. At a steady SYNC rate both flip together; in a
// stall only the first does. With sync_period_ns = 0 (a master that sends SYNCs irregularly, or
// none) the wall-time rule alone applies. Pure: no clock, no allocation.

#include <cstdint>

namespace antisway::drivers::canopen {

class SyncPdoAge {
 public:
  // stale_after_ns = 0: never stale.
  SyncPdoAge(std::uint64_t stale_after_ns, std::uint64_t sync_period_ns);

  void sync_sent() { ++syncs_; }
  void arrived(std::uint64_t time_ns);
  // Whether the value that arrived last is stale at now_ns (false before any value: no data is
  // the caller's own state). A value stamped after now_ns (clock skew between stamps) is fresh.
  bool stale(std::uint64_t now_ns) const;
  // SYNCs sent since the last value arrived.
  std::uint64_t syncs_since_value() const { return syncs_ - syncs_at_value_; }
  bool has_value() const { return have_value_; }
  std::uint64_t time_ns() const { return time_ns_; }  // of the last value (0 before any)
  std::uint64_t stale_after_syncs() const { return stale_after_syncs_; }

 private:
  std::uint64_t stale_after_ns_;
  std::uint64_t stale_after_syncs_;  // 0 with sync_period_ns = 0: wall time alone
  std::uint64_t syncs_ = 0;
  std::uint64_t syncs_at_value_ = 0;
  std::uint64_t time_ns_ = 0;
  bool have_value_ = false;
};

}  // namespace antisway::drivers::canopen
