// HoistingMpc::step rebuilds the model, the condensed QP and the offsets every period the rope
// moves; none of that may touch the heap after construction. Counted by common/rt/alloc_counter
// (the malloc family in normal builds, operator new under the sanitizers).
#include <gtest/gtest.h>

#include <cstddef>
#include <random>
#include <vector>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "control/hoisting_mpc.hpp"

namespace antisway::control {
namespace rt = antisway::rt;
namespace {

void expect_no_allocation(const MpcConfig& c) {
  HoistingMpc mpc(c);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<State> states;
  for (int i = 0; i < 300; ++i) states.emplace_back(5 * u(rng), 1.5 * u(rng), 0.3 * u(rng), u(rng));
  MpcPlan plan;
  int constrained = 0;
  double l = 0.5;
  const rt::alloc_counter::Scope scope;
  for (const State& x : states) {
    l += 0.4 * c.period_s * 10.0;  // a new rope every period, 0.5 m to 10 m and back
    if (l > 10.0) l = 0.5;
    mpc.step(x, 2.0 * x[kThetaDot], RopeMotion{l, 0.4, 0.05}, plan);
    constrained += plan.iterations > 0;
  }
  EXPECT_EQ(scope.allocations(), 0u)
      << "N_P " << c.prediction_horizon << ", N_C " << c.control_horizon << ", soft "
      << (c.limits.sway_max_deg > 0.0);
  EXPECT_GT(constrained, 30);
}

TEST(HoistingMpcNoAllocation, RebuildAndSolveDoNotAllocate) {
  if (rt::alloc_counter::coverage() == rt::alloc_counter::Coverage::kNone) GTEST_SKIP();
  {
    const rt::alloc_counter::Scope probe_scope;
    { std::vector<double> probe(100, 1.0); }
    ASSERT_GT(probe_scope.allocations(), 0u) << "the allocation counter does not work";
  }

  MpcConfig c;
  c.prediction_horizon = 263;
  expect_no_allocation(c);
  c.control_horizon = kMaxControlHorizon;  // large enough for Eigen's blocked products
  expect_no_allocation(c);
  MpcConfig soft;
  soft.prediction_horizon = 263;
  soft.limits.sway_max_deg = 3.0;
  soft.terminal_step = 100;
  soft.terminal_weight = 0.5;
  expect_no_allocation(soft);
}

}  // namespace
}  // namespace antisway::control
