// The antisway scheme: MPC-PID with the estimated unmodelled force cancelled at 1 kHz, a stop
// that weighs the swing, and a hold once cart and load are still.
// Contract: ControllerScheme's: tick() on the RT thread never allocates; plan() and after_plan()
// on the MPC thread allocate only to condense the plans again for a rope found from the swing;
// no I/O, threads or clocks. The free functions after the factory are the scheme's rules.
#pragma once

#include <memory>

#include "control/controller_scheme.hpp"

namespace antisway::control {

// MPC-PID with (README, "antisway"): the unmodelled force cancelled at 1 kHz, a second MPC that
// weighs the swing while the operator reference is 0, and the at-rest rule that holds once cart
// and load are still. Throws std::invalid_argument on an inconsistent configuration.
std::unique_ptr<ControllerScheme> make_antisway_scheme(const SchemeConfig& config);

// The scheme's rules (tested one by one in tests/unit/test_antisway_scheme.cpp).

// The force the velocity loop adds to cancel the estimated unmodelled force d: d enters the
// model like the drive force (x' = A x + B (u + d)), so the drive adds -d, limited to
// +-share_max * force_limit_n.
double disturbance_feedforward_n(double force_disturbance_n, double force_limit_n,
                                 double share_max);

// The velocity loop's settings: SchemeConfig::pid, with kp and ti from AntiswayConfig when its
// pid_kp > 0 (set by controller.tuning: auto), as a PI loop.
PidConfig antisway_pid(const SchemeConfig& config);

// The time constant of the low-pass on the estimated unmodelled force before it is cancelled:
// AntiswayConfig::disturbance_filter_s, or when that is <= 0 the velocity loop's own time constant
// 1 / wc = M / kp (M = m_C + m_p of the model): the estimate's noise above the loop's bandwidth
// would only make force chatter, and the loop could not follow it anyway.
double disturbance_filter_time_s(const SchemeConfig& config);

// The stopping plan's cost weights from the swing-energy weight q (AntiswayConfig):
// lambda_1 = q l^2 on theta_dot^2 and lambda_theta = q (l wn)^2 on theta^2.
struct StopWeights {
  double sway_rate = 0.0;
  double sway_angle = 0.0;
};
StopWeights stop_weights(const CraneParams& model, double swing_weight);

}  // namespace antisway::control
