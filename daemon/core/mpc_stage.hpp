#pragma once
// The MPC side of a controller scheme: one solve per MPC period from the newest state snapshot,
// producing the plan message the RT side takes (plan_selector.hpp does the RT-side fallback).
// No clock and no thread: the daemon's MPC thread calls run() every MPC period and stamps the
// solve time; the lockstep harness calls it inline.

#include <cstdint>

#include "control/controller_scheme.hpp"
#include "daemon/core/estimator_retuner.hpp"
#include "daemon/core/state_snapshot.hpp"

namespace antisway::core {

class MpcStage {
 public:
  explicit MpcStage(control::ControllerScheme& scheme) : scheme_(scheme) {}

  // scheme.plan() from the snapshot's state and reference. A snapshot without a valid estimate,
  // or a scheme without MPC, gives an unusable message (status kNotSolved). Does not allocate
  // (the active-set solver; Ipopt allocates inside its own solve).
  PlanMessage run(const StateSnapshot& snapshot);
  // After the plan of run() is handed over: the scheme's work without a deadline
  // (ControllerScheme::after_plan; may allocate).
  // With a retuner, the loop's Kalman filter follows the rope the last snapshot brought.
  void after_plan() {
    scheme_.after_plan();
    if (retuner_ != nullptr) retuner_->update(last_rope_m_);
  }
  void set_retuner(EstimatorRetuner* retuner) { retuner_ = retuner; }

  std::uint64_t solves() const { return solves_; }
  std::uint64_t failures() const { return failures_; }  // solves that were not usable
  std::uint64_t consecutive_failures() const { return consecutive_failures_; }
  bool has_usable_plan() const { return have_usable_; }

 private:
  control::ControllerScheme& scheme_;
  EstimatorRetuner* retuner_ = nullptr;
  double last_rope_m_ = 0.0;
  std::uint64_t solves_ = 0, failures_ = 0, consecutive_failures_ = 0;
  bool have_usable_ = false;
};

}  // namespace antisway::core
