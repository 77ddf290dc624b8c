#include "daemon/core/mpc_stage.hpp"

#include <cmath>

namespace antisway::core {

PlanMessage MpcStage::run(const StateSnapshot& snapshot) {
  PlanMessage m;
  m.first_tick = snapshot.tick;
  if (!snapshot.estimate_valid || !scheme_.uses_mpc()) return m;
  const control::State x(snapshot.state[0], snapshot.state[1], snapshot.state[2],
                         snapshot.state[3]);
  scheme_.observe_disturbance_for_plan(snapshot.force_disturbance_n);
  if (snapshot.rope_length_m > 0.0) scheme_.observe_rope_length_for_plan(snapshot.rope_length_m);
  scheme_.observe_rope_speed_for_plan(snapshot.rope_speed_mps);
  last_rope_m_ = snapshot.rope_length_m;
  m.status = scheme_.plan(x, snapshot.reference_mps, m.plan);
  ++solves_;
  const bool solved = m.status == control::SolveStatus::kOptimal ||
                      m.status == control::SolveStatus::kIterationLimit;
  m.usable = solved && std::isfinite(m.plan.force_n);
  if (m.usable) {
    have_usable_ = true;
    consecutive_failures_ = 0;
  } else {
    ++failures_;
    ++consecutive_failures_;
  }
  return m;
}

}  // namespace antisway::core
