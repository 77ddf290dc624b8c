// HoistingMpc::step rebuilds the model, the condensed QP and the offsets every period the rope
// moves; none of that may touch the heap after construction. Counts calls into glibc's allocator
// as test_mpc_no_alloc does; sanitizer builds have their own allocator, so the check is skipped
// there.
#include <gtest/gtest.h>

#include <cstddef>
#include <random>
#include <vector>

#include "control/hoisting_mpc.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ANTISWAY_COUNT_ALLOCATIONS 0
#else
#define ANTISWAY_COUNT_ALLOCATIONS 1
#endif

namespace {
std::size_t g_allocations = 0;
}

#if ANTISWAY_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) {
  ++g_allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  ++g_allocations;
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
}
#endif

namespace antisway::control {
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
  const std::size_t before = g_allocations;
  for (const State& x : states) {
    l += 0.4 * c.period_s * 10.0;  // a new rope every period, 0.5 m to 10 m and back
    if (l > 10.0) l = 0.5;
    mpc.step(x, 2.0 * x[kThetaDot], RopeMotion{l, 0.4, 0.05}, plan);
    constrained += plan.iterations > 0;
  }
  EXPECT_EQ(g_allocations, before)
      << "N_P " << c.prediction_horizon << ", N_C " << c.control_horizon << ", soft "
      << (c.limits.sway_max_deg > 0.0);
  EXPECT_GT(constrained, 30);
}

TEST(HoistingMpcNoAllocation, RebuildAndSolveDoNotAllocate) {
  if (!ANTISWAY_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocator not countable under sanitizers";
  const std::size_t before_probe = g_allocations;
  { std::vector<double> probe(100, 1.0); }
  ASSERT_GT(g_allocations, before_probe) << "the allocation counter does not work";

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
