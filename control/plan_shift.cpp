#include "control/plan_shift.hpp"

#include <algorithm>

namespace antisway::control {

MpcPlan shifted_plan(const MpcPlan& base, int shift, int first_substep, const State& x,
                     const DiscreteModel& substep_model) {
  MpcPlan p = base;
  const int horizon = std::max(base.control_horizon, 1);
  for (int i = 0; i < kMaxControlHorizon; ++i) {
    const int from = std::min(i + shift, horizon - 1);
    p.forces_n[static_cast<std::size_t>(i)] = base.forces_n[static_cast<std::size_t>(from)];
  }
  p.force_n = p.forces_n[0];
  State xs = x;
  for (int j = 0; j < base.substeps; ++j) {
    if (j >= first_substep) xs = substep_model.Ad * xs + substep_model.Bd * p.force_n;
    p.substep_cart_velocity_mps[static_cast<std::size_t>(j)] = xs[kCartVel];
  }
  if (base.substeps > 0) {
    p.cart_velocity_next_mps =
        p.substep_cart_velocity_mps[static_cast<std::size_t>(base.substeps - 1)];
  }
  return p;
}

}  // namespace antisway::control
