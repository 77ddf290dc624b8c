#include "daemon/core/mpc_stage.hpp"

#include <cmath>
#include <stdexcept>

namespace antisway::core {

MpcStage::MpcStage(control::ControllerScheme& scheme, const PlanHandover& handover)
    : scheme_(scheme), handover_ticks_(handover.ticks) {
  if (handover.ticks < 0) throw std::invalid_argument("PlanHandover.ticks < 0");
  if (handover.ticks > 0) {
    if (!(handover.pid_period_s > 0.0)) {
      throw std::invalid_argument("PlanHandover.pid_period_s must be > 0");
    }
    tick_model_ =
        control::discretize_zoh(control::continuous_model(handover.model), handover.pid_period_s);
  }
}

PlanMessage MpcStage::run(const StateSnapshot& snapshot) {
  PlanMessage m;
  m.first_tick = snapshot.tick + static_cast<std::uint64_t>(handover_ticks_);
  if (!snapshot.estimate_valid || !scheme_.uses_mpc()) return m;
  control::State x(snapshot.state[0], snapshot.state[1], snapshot.state[2], snapshot.state[3]);
  // Over the tick now running the previous plan's force acts (its feedforward; the plan's force
  // is constant over an MPC period, so the previous tick's is this one's): the MPC's own model
  // carried one period on. Not the total force with the estimated unmodelled force: the plan is
  // for the nominal model, and in a loaded VM, where the drive's frames sometimes straddle the
  // tick, that estimate jumps by hundreds of newtons, which one tick ahead (0.13 m/s at 10 ms)
  // made the cruise swing by up to 19 deg.
  const double force_n = std::isfinite(snapshot.force_ff_n) ? snapshot.force_ff_n : 0.0;
  for (int i = 0; i < handover_ticks_; ++i) {
    x = tick_model_.Ad * x + tick_model_.Bd * force_n;
  }
  scheme_.observe_disturbance_for_plan(snapshot.force_disturbance_n);
  if (snapshot.rope_length_m > 0.0) scheme_.observe_rope_length_for_plan(snapshot.rope_length_m);
  m.status = scheme_.plan(x, snapshot.reference_mps, m.plan);
  ++solves_;
  const bool solved = m.status == control::SolveStatus::kOptimal ||
                      m.status == control::SolveStatus::kIterationLimit;
  m.usable = solved && std::isfinite(m.plan.force_n);
  if (m.usable) {
    have_usable_ = true;
    last_usable_tick_ = m.first_tick;
    consecutive_failures_ = 0;
  } else {
    ++failures_;
    ++consecutive_failures_;
  }
  return m;
}

std::uint64_t MpcStage::plan_age_ticks(std::uint64_t now_tick) const {
  if (!have_usable_ || now_tick < last_usable_tick_) return 0;
  return now_tick - last_usable_tick_;
}

}  // namespace antisway::core
