#pragma once
// The MPC stage run synchronously inside the loop's snapshot publication: every period_ticks-th
// snapshot is solved at once and its plan is what the same tick takes. This is the offline
// runner's timing (plan and first PID step from the same state), used by the lockstep harness
// and by anything that wants the daemon's logic without threads. Not for the real-time loop.

#include <cstdint>

#include "daemon/core/mpc_stage.hpp"
#include "daemon/core/state_snapshot.hpp"

namespace antisway::core {

class InlineMpc final : public SnapshotSink, public PlanSource {
 public:
  InlineMpc(MpcStage& stage, int period_ticks) : stage_(stage), period_(period_ticks) {}

  void publish(const StateSnapshot& snapshot) noexcept override {
    last_ = snapshot;
    // The first snapshot at or after each period's start (a late loop's tick count jumps), as
    // the daemon's MPC thread does.
    if (period_ > 0 && (!solved_ || snapshot.tick >= next_due_tick_)) {
      const auto period = static_cast<std::uint64_t>(period_);
      solved_ = true;
      next_due_tick_ = (snapshot.tick / period + 1) * period;
      pending_ = stage_.run(snapshot);
      stage_.after_plan();
      fresh_ = true;
    }
  }
  bool take(PlanMessage& out) noexcept override {
    if (!fresh_) return false;
    out = pending_;
    fresh_ = false;
    return true;
  }
  const StateSnapshot& last_snapshot() const { return last_; }

 private:
  MpcStage& stage_;
  int period_;
  StateSnapshot last_{};
  PlanMessage pending_{};
  bool fresh_ = false;
  bool solved_ = false;
  std::uint64_t next_due_tick_ = 0;
};

}  // namespace antisway::core
