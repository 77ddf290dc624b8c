#pragma once
// A controller configuration moved to another control cycle (the PID = SYNC period): what stays
// the same is what is physical. The MPC period becomes the shortest whole multiple of the new
// cycle that is not shorter than the configured one (24 ms: 24, 24, 25, 30 ms at 1, 2, 5, 10 ms);
// its horizons keep their step counts. The estimator's inclinometer delay, configured in cycles,
// keeps its length in seconds (rounded to whole cycles, at least 0). Gains, weights and limits
// are unchanged. The vcan tests run at the cycle the test VM sustains through this, and so do
// their offline comparisons.

#include "daemon/config/controller_config.hpp"

namespace antisway::config {

// The MPC period for a cycle of `cycle_s` from a configured `mpc_period_s`.
double mpc_period_at_cycle(double mpc_period_s, double cycle_s);

// Delay steps of `steps` cycles of `from_cycle_s`, in cycles of `to_cycle_s` (rounded).
int delay_steps_at_cycle(int steps, double from_cycle_s, double to_cycle_s);

// `c` with pid.period_s = cycle_s and everything that derives from it (see above). Throws
// std::invalid_argument for a cycle that is not positive.
ControllerConfig at_cycle_period(ControllerConfig c, double cycle_s);

}  // namespace antisway::config
