#include "drivers/canopen/sync_pdo_age.hpp"

namespace antisway::drivers::canopen {

SyncPdoAge::SyncPdoAge(std::uint64_t stale_after_ns, std::uint64_t sync_period_ns)
    : stale_after_ns_(stale_after_ns),
      stale_after_syncs_(sync_period_ns == 0                    ? 0
                         : stale_after_ns / sync_period_ns == 0 ? 1
                                                                : stale_after_ns / sync_period_ns) {
}

void SyncPdoAge::arrived(std::uint64_t time_ns) {
  time_ns_ = time_ns;
  syncs_at_value_ = syncs_;
  have_value_ = true;
}

bool SyncPdoAge::stale(std::uint64_t now_ns) const {
  if (!have_value_ || stale_after_ns_ == 0) return false;
  const bool too_old = now_ns > time_ns_ && now_ns - time_ns_ > stale_after_ns_;
  if (stale_after_syncs_ == 0) return too_old;
  return too_old && syncs_since_value() > stale_after_syncs_;
}

}  // namespace antisway::drivers::canopen
