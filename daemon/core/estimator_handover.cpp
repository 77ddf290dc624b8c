#include "daemon/core/estimator_handover.hpp"

namespace antisway::core {

EstimatorHandover::~EstimatorHandover() {
  collect();
  delete offered_.exchange(nullptr, std::memory_order_acq_rel);  // offered, never taken
  delete loop_filter_;
}

void EstimatorHandover::collect() {
  // What the loop gave back is the filter it ran before the one it took: the daemon's original
  // (not ours to free) or one built here.
  control::StateEstimator* back = returned_.exchange(nullptr, std::memory_order_acq_rel);
  if (back != nullptr && back != original_) delete back;
  // The newest offer is no longer waiting: the loop runs it now.
  if (last_offered_ != nullptr && offered_.load(std::memory_order_acquire) == nullptr) {
    loop_filter_ = last_offered_;
    last_offered_ = nullptr;
  }
}

bool EstimatorHandover::busy() const {
  return offered_.load(std::memory_order_acquire) != nullptr ||
         returned_.load(std::memory_order_acquire) != nullptr;
}

bool EstimatorHandover::offer(std::unique_ptr<control::StateEstimator>& filter,
                              double rope_length_m) {
  collect();
  if (!filter || busy()) return false;
  last_offered_ = filter.release();
  offered_rope_m_.store(rope_length_m, std::memory_order_relaxed);
  offered_.store(last_offered_, std::memory_order_release);
  return true;
}

control::StateEstimator* EstimatorHandover::take(control::StateEstimator* current,
                                                 double& rope_length_m) {
  // Every tick asks: plain loads first, the read-modify-write only when there is something.
  if (offered_.load(std::memory_order_relaxed) == nullptr) return nullptr;
  // One slot back: the previous give-back must have been collected first.
  if (returned_.load(std::memory_order_acquire) != nullptr) return nullptr;
  control::StateEstimator* fresh = offered_.exchange(nullptr, std::memory_order_acq_rel);
  if (fresh == nullptr) return nullptr;
  rope_length_m = offered_rope_m_.load(std::memory_order_relaxed);
  // Before the give-back: once returned_ holds it, the builder may free `current`.
  fresh->adopt_state(*current);
  returned_.store(current, std::memory_order_release);
  return fresh;
}

}  // namespace antisway::core
