// PlanSelector: a late plan is shifted and its sub-step velocities predicted again from the state
// now by the 1 ms model, on the hoist's rope once it has moved far enough (follow_rope), against
// control::shifted_plan with that rope's model built here.
#include <gtest/gtest.h>

#include <cstring>

#include "control/crane_model.hpp"
#include "control/plan_shift.hpp"
#include "daemon/core/plan_selector.hpp"

namespace antisway::core {
namespace {

PlanMessage late_plan() {
  PlanMessage m;
  m.first_tick = 0;
  m.status = control::SolveStatus::kOptimal;
  m.usable = true;
  m.plan.status = control::SolveStatus::kOptimal;
  m.plan.control_horizon = 5;
  m.plan.substeps = 24;
  for (int i = 0; i < 5; ++i) m.plan.forces_n[static_cast<std::size_t>(i)] = 100.0 - 30.0 * i;
  m.plan.force_n = m.plan.forces_n[0];
  return m;
}

control::MpcPlan expected_shift(double rope_m, const control::State& x) {
  control::CraneParams p;
  p.rope_length_m = rope_m;
  return control::shifted_plan(late_plan().plan, 1, 0, x,
                               control::discretize_zoh(control::continuous_model(p), 0.001));
}

bool same(const control::MpcPlan& a, const control::MpcPlan& b) {
  return std::memcmp(&a, &b, sizeof(control::MpcPlan)) == 0;
}

TEST(PlanSelector, ALatePlanIsPredictedOnTheRopeTheHoistReports) {
  PlanSelectorConfig c;  // the paper's crane, 1.5 m
  PlanSelector selector(c);
  ASSERT_TRUE(selector.offer(late_plan()));
  // The load swinging: the rope length changes the sub-step prediction.
  const control::State x(0.2, 0.8, 0.05, -0.1);
  SelectedPlan s = selector.select(24, x);  // one MPC period late
  ASSERT_EQ(s.choice, PlanChoice::kShifted);
  EXPECT_TRUE(same(*s.plan, expected_shift(1.5, x)));
  EXPECT_FALSE(same(*s.plan, expected_shift(3.0, x)));

  selector.follow_rope(3.0);
  s = selector.select(24, x);
  EXPECT_TRUE(same(*s.plan, expected_shift(3.0, x)));
  // Under kRopeFollowShare (0.5 %) of the rope it is built for: the model stays.
  selector.follow_rope(3.0 * (1.0 + 0.5 * PlanSelector::kRopeFollowShare));
  EXPECT_TRUE(same(*selector.select(24, x).plan, expected_shift(3.0, x)));
  // Nonsense is ignored.
  selector.follow_rope(0.0);
  selector.follow_rope(-1.0);
  EXPECT_TRUE(same(*selector.select(24, x).plan, expected_shift(3.0, x)));
}

}  // namespace
}  // namespace antisway::core
