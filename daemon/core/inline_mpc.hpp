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
    if (period_ > 0 && snapshot.tick % static_cast<std::uint64_t>(period_) == 0) {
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
};

}  // namespace antisway::core
