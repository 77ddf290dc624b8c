#pragma once
// SYNC producer (CiA 301 7.2.5): COB-ID 0x080, no data, or one counter byte when the
// synchronous counter overflow value (object 0x1019) is 2..240. The caller sends the frame each
// communication cycle; no clock here.

#include <cstdint>
#include <optional>

#include "drivers/can/can_frame.hpp"

namespace antisway::drivers::canopen {

class SyncProducer {
 public:
  // counter_overflow: 0 = SYNC without counter; 2..240 = counter runs 1..counter_overflow.
  // Throws std::invalid_argument for 1 or values above 240 (reserved in CiA 301).
  explicit SyncProducer(std::uint8_t counter_overflow = 0);

  // The frame for the next cycle (advances the counter).
  CanFrame next_frame();
  // Restarts the counter at 1, e.g. after NMT start (CiA 301 requires it after the counter
  // starts being used).
  void reset_counter() { counter_ = 1; }
  std::uint8_t counter_overflow() const { return overflow_; }

 private:
  std::uint8_t overflow_;
  std::uint8_t counter_ = 1;
};

bool is_sync_frame(const CanFrame& frame);
// The counter of a SYNC frame, nullopt if it has none.
std::optional<std::uint8_t> sync_counter(const CanFrame& frame);

}  // namespace antisway::drivers::canopen
