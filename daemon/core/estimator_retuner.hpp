#pragma once
// The Kalman filter retuned for the rope found from the swing: on the MPC thread, after its plan
// (MpcStage::after_plan), a filter for the estimated rope is built (it allocates, and takes 1-7 ms
// with a 10-40 tick inclinometer delay) once the estimate is update_share off the rope of the
// newest filter, and offered to the loop (EstimatorHandover), which takes it over on its next tick
// with the estimate as it stands.

#include "control/state_estimator.hpp"
#include "daemon/core/estimator_handover.hpp"

namespace antisway::core {

class EstimatorRetuner {
 public:
  // base: the loop's filter's configuration (its model's rope the configured one). Throws
  // std::invalid_argument unless 0 < update_share <= 1.
  EstimatorRetuner(const control::EstimatorConfig& base, double update_share,
                   EstimatorHandover& handover);

  // The rope length from the swing (the configured one until there is an estimate; <= 0 or not
  // finite: ignored).
  void update(double rope_estimate_m);
  // The rope of the newest filter offered (the configured one before the first).
  double rope_m() const { return rope_m_; }
  int offers() const { return offers_; }

 private:
  control::EstimatorConfig base_;
  double update_share_;
  EstimatorHandover& handover_;
  double rope_m_;
  int offers_ = 0;
};

}  // namespace antisway::core
