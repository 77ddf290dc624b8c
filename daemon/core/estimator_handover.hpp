#pragma once
// A Kalman filter built for another rope, handed from the thread that builds it (the MPC thread:
// it may allocate) to the 1 kHz loop, which takes it over on a tick boundary without allocating
// or freeing: one slot each way, lock-free. The loop gives back the filter it stops using; the
// builder frees it on its next call (never the original, which the daemon owns).

#include <atomic>
#include <memory>

#include "control/state_estimator.hpp"

namespace antisway::core {

class EstimatorHandover {
 public:
  // `original`: the filter the loop starts with (owned by the caller, never freed here).
  explicit EstimatorHandover(const control::StateEstimator* original) : original_(original) {}
  // Frees every filter it built, the loop's current one included: destroy it after the loop.
  ~EstimatorHandover();
  EstimatorHandover(const EstimatorHandover&) = delete;
  EstimatorHandover& operator=(const EstimatorHandover&) = delete;

  // Builder's thread. Frees what the loop gave back, then offers `filter` (built for
  // rope_length_m) unless one is still waiting or not yet given back: false then, and `filter`
  // is left to the caller.
  bool offer(std::unique_ptr<control::StateEstimator>& filter, double rope_length_m);
  // Builder's thread: frees what the loop gave back.
  void collect();
  // Builder's thread: an offer is waiting or the loop has not given back its previous filter.
  bool busy() const;

  // The loop's thread. The offered filter and its rope, or nullptr. The offered filter first
  // takes over `current`'s estimate (StateEstimator::adopt_state), then `current` is given back:
  // from then on the builder may free it, so the loop must switch to the returned filter at once.
  control::StateEstimator* take(control::StateEstimator* current, double& rope_length_m);

 private:
  const control::StateEstimator* original_;
  std::atomic<control::StateEstimator*> offered_{nullptr};
  std::atomic<double> offered_rope_m_{0.0};
  std::atomic<control::StateEstimator*> returned_{nullptr};
  // The builder's side only: its newest offer (until it sees it taken), and the filter the loop
  // runs when that is one built here (freed on destruction; the loop must have stopped).
  control::StateEstimator* last_offered_ = nullptr;
  control::StateEstimator* loop_filter_ = nullptr;
};

}  // namespace antisway::core
