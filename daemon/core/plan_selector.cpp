#include "daemon/core/plan_selector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "control/plan_shift.hpp"

namespace antisway::core {

const char* to_string(PlanChoice choice) {
  switch (choice) {
    case PlanChoice::kNone:
      return "none";
    case PlanChoice::kFresh:
      return "fresh";
    case PlanChoice::kShifted:
      return "shifted";
    case PlanChoice::kExpired:
      return "expired";
  }
  return "unknown";
}

namespace {

bool finite_plan(const control::MpcPlan& p) {
  if (!std::isfinite(p.force_n) || !std::isfinite(p.cart_velocity_next_mps)) return false;
  if (p.control_horizon < 0 || p.control_horizon > control::kMaxControlHorizon) return false;
  if (p.substeps < 0 || p.substeps > control::kMaxPlanSubsteps) return false;
  for (int i = 0; i < p.control_horizon; ++i) {
    if (!std::isfinite(p.forces_n[static_cast<std::size_t>(i)])) return false;
  }
  for (int j = 0; j < p.substeps; ++j) {
    if (!std::isfinite(p.substep_cart_velocity_mps[static_cast<std::size_t>(j)])) return false;
  }
  return true;
}

}  // namespace

PlanSelector::PlanSelector(const PlanSelectorConfig& config) : config_(config) {
  if (config.period_ticks < 1) throw std::invalid_argument("PlanSelectorConfig.period_ticks < 1");
  if (config.max_shift_periods < 1) {
    throw std::invalid_argument("PlanSelectorConfig.max_shift_periods < 1");
  }
  if (!(config.substep_period_s > 0.0)) {
    throw std::invalid_argument("PlanSelectorConfig.substep_period_s must be > 0");
  }
  substep_model_ =
      control::discretize_zoh(control::continuous_model(config.model), config.substep_period_s);
  substep_rope_m_ = config.model.rope_length_m;
}

void PlanSelector::follow_rope(double length_m) {
  if (!(std::isfinite(length_m) && length_m > 0.0)) return;
  if (std::abs(length_m - substep_rope_m_) < kRopeFollowShare * substep_rope_m_) return;
  control::CraneParams at = config_.model;
  at.rope_length_m = length_m;
  substep_model_ = control::discretize_zoh(control::continuous_model(at), config_.substep_period_s);
  substep_rope_m_ = length_m;
  shifted_for_ = -1;  // a shifted plan is predicted again on the new model
}

bool PlanSelector::offer(const PlanMessage& message) {
  const bool older = have_plan_ && message.first_tick < current_.first_tick;
  if (!message.usable || older || !finite_plan(message.plan)) {
    ++rejected_;
    return false;
  }
  current_ = message;
  have_plan_ = true;
  shifted_for_ = -1;
  ++taken_;
  return true;
}

void PlanSelector::build_shifted(int shift, int first_substep, const control::State& x) {
  shifted_ = control::shifted_plan(current_.plan, shift, first_substep, x, substep_model_);
  shifted_for_ = shift;
}

SelectedPlan PlanSelector::select(std::uint64_t now_tick, const control::State& x) {
  SelectedPlan s;
  if (!have_plan_) {
    s.plan = &zero_plan_;
    s.choice = PlanChoice::kNone;
    return s;
  }
  s.age_ticks = now_tick >= current_.first_tick ? now_tick - current_.first_tick : 0;
  const auto period = static_cast<std::uint64_t>(config_.period_ticks);
  const std::uint64_t shift = s.age_ticks / period;
  s.substep = static_cast<int>(s.age_ticks % period);
  if (shift == 0) {
    s.plan = &current_.plan;
    s.choice = PlanChoice::kFresh;
    return s;
  }
  const int clamped = static_cast<int>(
      std::min<std::uint64_t>(shift, static_cast<std::uint64_t>(control::kMaxControlHorizon)));
  if (clamped != shifted_for_ && x.allFinite()) build_shifted(clamped, s.substep, x);
  if (shifted_for_ < 0) build_shifted(clamped, s.substep, control::State::Zero());
  s.plan = &shifted_;
  s.shift_periods = static_cast<int>(shift);
  s.choice = shift > static_cast<std::uint64_t>(config_.max_shift_periods) ? PlanChoice::kExpired
                                                                           : PlanChoice::kShifted;
  return s;
}

}  // namespace antisway::core
