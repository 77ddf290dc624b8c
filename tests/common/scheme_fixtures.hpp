// Scheme configurations and plans the scheme tests share.
#pragma once

#include "control/controller_scheme.hpp"

namespace antisway::test {

// The paper's scheme settings, the PID saturating at the force limits.
inline control::SchemeConfig paper_scheme(control::SchemeKind kind) {
  control::SchemeConfig c;
  c.kind = kind;
  c.pid.output_min = c.mpc.limits.force_min_n;
  c.pid.output_max = c.mpc.limits.force_max_n;
  return c;
}

// An optimal plan with force `force_n`, next cart velocity 0.24 m/s and 24 sub-steps whose
// predicted velocities rise by 0.01 m/s each (element j: 0.01 (j + 1)).
inline control::MpcPlan fake_plan(double force_n) {
  control::MpcPlan p;
  p.status = control::SolveStatus::kOptimal;
  p.force_n = force_n;
  p.cart_velocity_next_mps = 0.24;
  p.substeps = 24;
  for (int j = 0; j < 24; ++j) p.substep_cart_velocity_mps[j] = 0.01 * (j + 1);
  return p;
}

}  // namespace antisway::test
