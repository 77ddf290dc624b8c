#include "control/plan_mpc.hpp"

#include <stdexcept>

namespace antisway::control {

PlanMpc::PlanMpc(const MpcConfig& config, PlanRope rope) {
  if (rope == PlanRope::kHoisted) {
    hoisted_ = std::make_unique<HoistingMpc>(config, SwayWeights::kScaledWithRope);
  } else {
    fixed_ = std::make_unique<Mpc>(config);
  }
}

SolveStatus PlanMpc::step(const State& x, double reference_mps, const RopeMotion& rope,
                          MpcPlan& plan) {
  return hoisted_ ? hoisted_->step(x, reference_mps, rope, plan)
                  : fixed_->step(x, reference_mps, plan);
}

void PlanMpc::reset() {
  if (hoisted_) {
    hoisted_->reset();
  } else {
    fixed_->reset();
  }
}

void PlanMpc::adopt_warm_start(const PlanMpc& previous) {
  if (hoisted_ && previous.hoisted_) {
    hoisted_->adopt_warm_start(*previous.hoisted_);
  } else if (fixed_ && previous.fixed_) {
    fixed_->adopt_warm_start(*previous.fixed_);
  } else {
    throw std::invalid_argument("MPC: a warm start from a plan on another kind of rope");
  }
}

}  // namespace antisway::control
