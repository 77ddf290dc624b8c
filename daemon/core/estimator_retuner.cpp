#include "daemon/core/estimator_retuner.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>

namespace antisway::core {

EstimatorRetuner::EstimatorRetuner(const control::EstimatorConfig& base, double update_share,
                                   EstimatorHandover& handover)
    : base_(base),
      update_share_(update_share),
      handover_(handover),
      rope_m_(base.model.rope_length_m) {
  if (!(update_share > 0.0 && update_share <= 1.0)) {
    throw std::invalid_argument("estimator retuner: update_share must be in (0, 1]");
  }
}

void EstimatorRetuner::update(double rope_estimate_m) {
  handover_.collect();
  if (!std::isfinite(rope_estimate_m) || rope_estimate_m <= 0.0) return;
  if (std::abs(rope_estimate_m - rope_m_) <= update_share_ * rope_m_) return;
  if (handover_.busy()) return;  // the loop has not taken the last one yet
  control::EstimatorConfig c = base_;
  c.model.rope_length_m = rope_estimate_m;
  auto filter = std::make_unique<control::StateEstimator>(c);
  if (handover_.offer(filter, rope_estimate_m)) {
    rope_m_ = rope_estimate_m;
    ++offers_;
  }
}

}  // namespace antisway::core
