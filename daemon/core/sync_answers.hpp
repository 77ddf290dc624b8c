#pragma once
// Which SYNC the drive's feedback answers. The drive's TPDO1 (statusword, velocity) and TPDO2
// (position, torque) are synchronous with transmission type 1, as the daemon commissions them:
// each SYNC the loop sends is answered by one of each. Counting the SYNCs sent and the answers
// received tells a tick whether the newest frames it read answer the last SYNC or an earlier
// one: when a slow drive's (or a loaded machine's) answers straddle the tick, the next tick may
// read only the previous SYNC's pair, and that position, v T behind the present, taken for the
// present turns into a jump of the velocity estimate and a full-force kick of the PID.
//
// A frame lost on the way (a receive queue overrun, a drive that missed a SYNC) would leave the
// count behind for good; answers that keep arriving while the count stays behind for
// `forgive_ticks` ticks in a row are taken as that, and the count starts again from the present.
// A drive that is silent (rebooting, disconnected) only lets the backlog grow. Pure: no clock,
// no allocation.

#include <cstdint>

namespace antisway::core {

class SyncAnswers {
 public:
  enum class Channel : std::uint8_t { kTpdo1, kTpdo2 };

  // Throws std::invalid_argument for forgive_ticks < 1.
  explicit SyncAnswers(std::uint64_t forgive_ticks);

  void sync_sent() { ++syncs_; }
  void answer(Channel c);

  // At the start of a tick, after its frames: true when both of the drive's newest TPDOs answer
  // the last SYNC sent (and at least one of each came since the previous call).
  bool current();

  // Whether any answer came before the last call to current() (current or not).
  bool answered() const { return answered_; }
  // SYNCs sent whose answer on that channel has not come (after the last call to current()).
  std::uint64_t backlog(Channel c) const;
  // Ticks on which the count started again from the present (either channel or both).
  std::uint64_t forgiven() const { return forgiven_; }

 private:
  struct Count {
    std::uint64_t answers = 0;
    bool arrived = false;  // since the previous current()
    std::uint64_t behind_ticks = 0;
  };
  bool settle(Count& c, bool& forgave);  // true when this channel is current

  std::uint64_t forgive_ticks_;
  std::uint64_t syncs_ = 0;
  Count tpdo1_, tpdo2_;
  std::uint64_t forgiven_ = 0;
  bool answered_ = false;
};

}  // namespace antisway::core
