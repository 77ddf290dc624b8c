// A late MPC plan standing in for the one that did not come: its sequence shifted by whole MPC
// periods and its sub-step velocities predicted again.
// Contract: SI units; the daemon's plan selector calls it on the RT thread; no allocation.
#pragma once

#include "control/crane_model.hpp"
#include "control/mpc.hpp"

namespace antisway::control {

// A plan `shift` MPC periods after its own first tick, standing in for a newer one: u_bar_{1+shift}
// of its sequence (the last one held beyond N_C), with the cart velocity of sub-steps from
// `first_substep` on predicted again from the state now under that force (the earlier sub-steps
// have passed and keep the current velocity). The daemon's plan selector runs on it when a plan
// is late; the offline runner uses it to model the MPC thread's hand-over. No allocation.
MpcPlan shifted_plan(const MpcPlan& base, int shift, int first_substep, const State& x,
                     const DiscreteModel& substep_model);

}  // namespace antisway::control
