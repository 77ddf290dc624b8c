#include "drivers/canopen/sync.hpp"

#include <stdexcept>
#include <string>

#include "drivers/canopen/cob_id.hpp"

namespace antisway::drivers::canopen {

SyncProducer::SyncProducer(std::uint8_t counter_overflow) : overflow_(counter_overflow) {
  if (counter_overflow == 1 || counter_overflow > 240) {
    throw std::invalid_argument("SYNC counter overflow value " + std::to_string(counter_overflow) +
                                " is reserved; use 0 (no counter) or 2..240");
  }
}

CanFrame SyncProducer::next_frame() {
  CanFrame f;
  f.id = kSyncCobId;
  if (overflow_ == 0) return f;
  f.len = 1;
  f.data[0] = counter_;
  counter_ = counter_ >= overflow_ ? 1 : static_cast<std::uint8_t>(counter_ + 1);
  return f;
}

bool is_sync_frame(const CanFrame& frame) {
  return frame.id == kSyncCobId && !frame.extended && !frame.rtr && frame.len <= 1;
}

std::optional<std::uint8_t> sync_counter(const CanFrame& frame) {
  if (!is_sync_frame(frame) || frame.len != 1) return std::nullopt;
  return frame.data[0];
}

}  // namespace antisway::drivers::canopen
