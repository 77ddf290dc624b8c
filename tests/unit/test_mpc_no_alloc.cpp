// The loop-facing calls (QP update, active-set solve, Mpc::step with the active-set solver) must
// not touch the heap after construction. This executable wraps glibc's allocator to count calls;
// sanitizer builds have their own allocator, so the check is skipped there.
#include <gtest/gtest.h>

#include <cstddef>
#include <random>

#include "control/active_set_qp_solver.hpp"
#include "control/mpc.hpp"
#include "control/mpc_condenser.hpp"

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

TEST(MpcNoAllocation, LoopCallsDoNotAllocate) {
  if (!ANTISWAY_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocator not countable under sanitizers";
  const std::size_t before_probe = g_allocations;
  { std::vector<double> probe(100, 1.0); }
  ASSERT_GT(g_allocations, before_probe) << "the allocation counter does not work";

  const MpcConfig c;
  Mpc mpc(c);
  const MpcCondenser condenser(discretize_zoh(continuous_model(c.model), c.period_s), OcpSettings{},
                               c.limits);
  ActiveSetQpSolver solver(condenser.structure(), 100);
  Eigen::VectorXd g(5), lbA(30), ubA(30), z = Eigen::VectorXd::Zero(5);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<State> states;
  for (int i = 0; i < 500; ++i) states.emplace_back(5 * u(rng), 1.5 * u(rng), 0.3 * u(rng), u(rng));
  MpcPlan plan;
  int iterations = 0;
  int constrained = 0;

  const std::size_t before = g_allocations;
  for (const State& x : states) {
    const double w = 2.0 * x[kThetaDot];
    condenser.update(x, w, g, lbA, ubA);
    solver.solve(g, lbA, ubA, z, iterations);
    constrained += iterations > 0;
    mpc.step(x, w, plan);
  }
  EXPECT_EQ(g_allocations, before);
  EXPECT_GT(constrained, 50);
}

}  // namespace
}  // namespace antisway::control
