#pragma once
// RT side of the MPC hand-over: which plan the 1 kHz tick runs on, and from which sub-step.
// A plan belongs to the tick of the snapshot it was computed from; its age in ticks is the
// sub-step. Once a whole MPC period has passed without a newer usable plan (late solve, failed
// solve) the tick runs on the previous plan shifted by the periods passed: u_bar_{1+k} of its
// sequence (the last one held beyond N_C), with the cart velocity per sub-step predicted again
// by the 1 ms model from the current state under that force. After max_shift_periods the plan
// has expired: the caller requests a controlled stop (it still gets the held plan meanwhile).
// No allocation, no clock.

#include <cstdint>

#include "control/crane_model.hpp"
#include "control/crane_params.hpp"
#include "control/mpc.hpp"
#include "daemon/core/state_snapshot.hpp"

namespace antisway::core {

struct PlanSelectorConfig {
  int period_ticks = 24;       // MPC period / PID period
  int max_shift_periods = 4;   // shifted plans allowed before the plan counts as expired
  control::CraneParams model;  // for the sub-step prediction of shifted plans
  double substep_period_s = 0.001;
};

enum class PlanChoice : std::uint8_t { kNone, kFresh, kShifted, kExpired };
const char* to_string(PlanChoice choice);

struct SelectedPlan {
  const control::MpcPlan* plan = nullptr;  // never null
  int substep = 0;
  PlanChoice choice = PlanChoice::kNone;
  std::uint64_t age_ticks = 0;
  int shift_periods = 0;
};

class PlanSelector {
 public:
  // Throws std::invalid_argument for a period or shift count < 1 or a bad model.
  explicit PlanSelector(const PlanSelectorConfig& config);

  // A plan from the MPC stage. Unusable or non-finite plans (and plans older than the current
  // one) are not taken: returns false.
  bool offer(const PlanMessage& message);
  // The plan for tick `now_tick` given the controller's state now.
  SelectedPlan select(std::uint64_t now_tick, const control::State& x);

  // With a hoist: shifted plans are predicted on this rope from now on (the model's otherwise).
  // Rebuilds the 1 ms model (a matrix exponential, no allocation) only once the rope has moved
  // kRopeFollowShare of the length it was built for: the prediction covers a few periods at most.
  void follow_rope(double length_m);
  static constexpr double kRopeFollowShare = 0.005;

  bool has_plan() const { return have_plan_; }
  std::uint64_t plans_taken() const { return taken_; }
  std::uint64_t plans_rejected() const { return rejected_; }

 private:
  void build_shifted(int shift, int first_substep, const control::State& x);

  PlanSelectorConfig config_;
  control::DiscreteModel substep_model_;
  double substep_rope_m_ = 0.0;  // the rope substep_model_ is for
  PlanMessage current_{};
  bool have_plan_ = false;
  control::MpcPlan zero_plan_{};
  control::MpcPlan shifted_{};
  int shifted_for_ = -1;  // shift the shifted_ plan was built for (-1: none)
  std::uint64_t taken_ = 0, rejected_ = 0;
};

}  // namespace antisway::core
