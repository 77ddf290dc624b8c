// The Kalman filter's hand-over from the MPC thread to the loop (core::EstimatorHandover,
// core::EstimatorRetuner): one slot each way, nothing freed on the loop's side, every filter
// built freed once, and under ThreadSanitizer with the two threads racing.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <thread>

#include "daemon/core/estimator_handover.hpp"
#include "daemon/core/estimator_retuner.hpp"

namespace antisway::core {
namespace {

control::EstimatorConfig config(double rope_m) {
  control::EstimatorConfig c;
  c.model.rope_length_m = rope_m;
  c.theta_delay_steps = 10;
  return c;
}

TEST(EstimatorHandover, OneOfferAtATimeAndTheLoopsFilterComesBack) {
  control::StateEstimator original(config(1.5));
  EstimatorHandover h(&original);
  double rope = 0.0;
  EXPECT_EQ(h.take(&original, rope), nullptr);  // nothing offered
  auto a = std::make_unique<control::StateEstimator>(config(2.0));
  control::StateEstimator* a_ptr = a.get();
  ASSERT_TRUE(h.offer(a, 2.0));
  EXPECT_EQ(a, nullptr);  // the handover owns it now
  auto b = std::make_unique<control::StateEstimator>(config(2.5));
  EXPECT_FALSE(h.offer(b, 2.5));  // one waits already: b stays with the caller
  EXPECT_NE(b, nullptr);
  EXPECT_TRUE(h.busy());
  original.reset(control::State(0.5, 0.2, 0.01, -0.02));
  control::StateEstimator* current = h.take(&original, rope);
  EXPECT_EQ(current, a_ptr);
  EXPECT_DOUBLE_EQ(rope, 2.0);
  EXPECT_EQ(current->state(), original.state());  // taken over before the original went back
  EXPECT_TRUE(h.busy());                          // the original came back and is not collected yet
  ASSERT_TRUE(h.offer(b, 2.5));  // offer() collects first (the original is not freed: ASan)
  // The loop cannot give back its filter before the previous give-back was collected.
  current = h.take(current, rope);
  EXPECT_DOUBLE_EQ(rope, 2.5);
  EXPECT_EQ(h.take(current, rope), nullptr);
  // Destruction frees a (given back, not collected) and b (the loop's): ASan checks both.
}

TEST(EstimatorRetuner, OffersAFilterOnceTheRopeMovedByTheShare) {
  control::StateEstimator original(config(1.5));
  EstimatorHandover h(&original);
  EstimatorRetuner r(config(1.5), 0.05, h);
  r.update(1.55);  // 3 %: not yet
  r.update(0.0);   // no estimate
  r.update(std::nan(""));
  EXPECT_EQ(r.offers(), 0);
  r.update(1.8);  // 20 %
  EXPECT_EQ(r.offers(), 1);
  EXPECT_DOUBLE_EQ(r.rope_m(), 1.8);
  r.update(2.4);  // not taken yet: nothing more
  EXPECT_EQ(r.offers(), 1);
  double rope = 0.0;
  control::StateEstimator* current = h.take(&original, rope);
  ASSERT_NE(current, nullptr);
  EXPECT_DOUBLE_EQ(rope, 1.8);
  r.update(1.85);  // within 5 % of 1.8
  EXPECT_EQ(r.offers(), 1);
  r.update(2.4);
  EXPECT_EQ(r.offers(), 2);
  EXPECT_THROW(EstimatorRetuner(config(1.5), 0.0, h), std::invalid_argument);
}

TEST(EstimatorHandover, TheLoopAndTheBuilderRace) {
  // The builder offers filters for ropes 1.0, 1.1, ... as fast as it can while the loop takes
  // them on its ticks; every rope the loop takes is newer than the last, and the filter it runs
  // is the one taken last (TSan sees the two threads).
  control::StateEstimator original(config(1.5));
  EstimatorHandover h(&original);
  std::atomic<bool> done{false};
  std::thread loop([&] {
    control::StateEstimator* current = &original;
    double last = 0.0;
    int taken = 0;
    while (!done.load(std::memory_order_acquire) || taken < 20) {
      double rope = 0.0;
      if (control::StateEstimator* fresh = h.take(current, rope)) {
        current = fresh;  // it took over the estimate before `current` went back
        EXPECT_GT(rope, last);
        last = rope;
        ++taken;
      }
      current->predict(0.0);
      std::this_thread::yield();
    }
  });
  int offered = 0;
  for (int i = 0; offered < 40; ++i) {
    auto f = std::make_unique<control::StateEstimator>(config(1.0 + 0.1 * offered));
    if (h.offer(f, 1.0 + 0.1 * offered)) ++offered;
    std::this_thread::yield();
  }
  done.store(true, std::memory_order_release);
  loop.join();
}

}  // namespace
}  // namespace antisway::core
