#pragma once
// The MPC side of a controller scheme: one solve per MPC period from the newest state snapshot,
// producing the plan message the RT side takes (plan_selector.hpp does the RT-side fallback).
// No clock and no thread: the daemon's MPC thread calls run() every MPC period and stamps the
// solve time; the lockstep harness calls it inline.

#include <cstdint>

#include "control/controller_scheme.hpp"
#include "control/crane_model.hpp"
#include "control/crane_params.hpp"
#include "daemon/core/state_snapshot.hpp"

namespace antisway::core {

// When a plan reaches the loop. Solved inline, the tick that took the snapshot runs it
// (ticks = 0: the offline runner's order). Solved on the MPC thread, it arrives while the next
// tick runs, so that tick is the first it can serve (ticks = 1): the stage then plans from the
// state the MPC's own model predicts for that tick (the snapshot's state carried one PID period
// on under the previous plan's force), not from a state one tick old.
struct PlanHandover {
  int ticks = 0;
  control::CraneParams model;  // the MPC's model
  double pid_period_s = 0.001;
};

class MpcStage {
 public:
  // Throws std::invalid_argument for ticks < 0 or a non-positive period with ticks > 0.
  explicit MpcStage(control::ControllerScheme& scheme, const PlanHandover& handover = {});

  // scheme.plan() from the snapshot's state (predicted ahead by the hand-over) and reference.
  // A snapshot without a valid estimate, or a scheme without MPC, gives an unusable message
  // (status kNotSolved). Does not allocate (the active-set solver; Ipopt allocates inside its
  // own solve).
  PlanMessage run(const StateSnapshot& snapshot);

  std::uint64_t solves() const { return solves_; }
  std::uint64_t failures() const { return failures_; }  // solves that were not usable
  std::uint64_t consecutive_failures() const { return consecutive_failures_; }
  bool has_usable_plan() const { return have_usable_; }
  // Ticks between `now_tick` and the first tick of the last usable plan (0 without one).
  std::uint64_t plan_age_ticks(std::uint64_t now_tick) const;

 private:
  control::ControllerScheme& scheme_;
  int handover_ticks_ = 0;
  control::DiscreteModel tick_model_;
  std::uint64_t solves_ = 0, failures_ = 0, consecutive_failures_ = 0;
  bool have_usable_ = false;
  std::uint64_t last_usable_tick_ = 0;
};

}  // namespace antisway::core
