#include "daemon/core/sync_answers.hpp"

#include <stdexcept>
#include <string>

namespace antisway::core {

SyncAnswers::SyncAnswers(std::uint64_t forgive_ticks) : forgive_ticks_(forgive_ticks) {
  if (forgive_ticks < 1) {
    throw std::invalid_argument("SyncAnswers: forgive_ticks must be at least 1, got " +
                                std::to_string(forgive_ticks));
  }
}

void SyncAnswers::answer(Channel c) {
  Count& n = c == Channel::kTpdo1 ? tpdo1_ : tpdo2_;
  ++n.answers;
  n.arrived = true;
}

bool SyncAnswers::settle(Count& c, bool& forgave) {
  // More answers than SYNCs: frames from before the count began (or after a forgiven loss).
  if (c.answers > syncs_) c.answers = syncs_;
  const bool arrived = c.arrived;
  c.arrived = false;
  if (c.answers == syncs_) {
    c.behind_ticks = 0;
    return arrived;
  }
  if (!arrived) return false;  // silent: the backlog only grows
  if (++c.behind_ticks < forgive_ticks_) return false;
  c.answers = syncs_;  // answers keep coming, one behind for good: a frame was lost
  c.behind_ticks = 0;
  forgave = true;
  return true;
}

bool SyncAnswers::current() {
  // Both channels are settled every tick (no short-circuit): each keeps its own count.
  answered_ = tpdo1_.arrived || tpdo2_.arrived;
  bool forgave = false;
  const bool velocity = settle(tpdo1_, forgave);
  const bool position = settle(tpdo2_, forgave);
  forgiven_ += forgave;
  return velocity && position;
}

std::uint64_t SyncAnswers::backlog(Channel c) const {
  const Count& n = c == Channel::kTpdo1 ? tpdo1_ : tpdo2_;
  return n.answers >= syncs_ ? 0 : syncs_ - n.answers;
}

}  // namespace antisway::core
