#include "daemon/core/feedback_age.hpp"

#include <algorithm>
#include <stdexcept>

namespace antisway::core {
namespace {

std::int64_t age(std::int64_t now_ns, bool have, std::uint64_t time_ns) {
  if (!have || time_ns == 0) return 0;
  return std::max<std::int64_t>(0, now_ns - static_cast<std::int64_t>(time_ns));
}

}  // namespace

FeedbackAges::FeedbackAges(std::int64_t period_ns) : period_ns_(period_ns) {
  if (period_ns <= 0) throw std::invalid_argument("FeedbackAges: period_ns must be > 0");
}

void FeedbackAges::update(std::int64_t now_ns, const drivers::DriveFeedback& drive,
                          const drivers::InclinometerReading& theta) {
  status_age_ns_ = age(now_ns, drive.have_status, drive.status_time_ns);
  position_age_ns_ = age(now_ns, drive.have_position, drive.position_time_ns);
  const bool have_theta = theta.status != drivers::InclinometerStatus::kNoData;
  theta_age_ns_ = age(now_ns, have_theta, theta.time_ns);
  // Received within (now - period, now]: the delay the estimator assumes; each whole period more
  // is one period of extra delay.
  theta_extra_periods_ = theta_age_ns_ > 0 ? (theta_age_ns_ - 1) / period_ns_ : 0;
  max_status_age_ns_ = std::max(max_status_age_ns_, status_age_ns_);
  max_position_age_ns_ = std::max(max_position_age_ns_, position_age_ns_);
  max_theta_extra_periods_ = std::max(max_theta_extra_periods_, theta_extra_periods_);
  if (have_theta && theta.time_ns != last_theta_time_ns_) {
    last_theta_time_ns_ = theta.time_ns;
    if (theta_extra_periods_ > 0) ++late_theta_samples_;
  }
}

}  // namespace antisway::core
