// Feedback ages by the frames' receive times (daemon/core/feedback_age.hpp), worked out by hand
// for a 1 ms loop.

#include <gtest/gtest.h>

#include <stdexcept>

#include "daemon/core/feedback_age.hpp"

namespace antisway::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;

drivers::InclinometerReading theta_at(std::uint64_t time_ns) {
  drivers::InclinometerReading r;
  r.status = drivers::InclinometerStatus::kOk;
  r.time_ns = time_ns;
  return r;
}

TEST(FeedbackAges, AgesFromTheReceiveStamps) {
  FeedbackAges ages(kMs);
  drivers::DriveFeedback fb;
  fb.have_status = true;
  fb.status_time_ns = 100 * kMs - 300'000;  // received 0.3 ms before the tick
  fb.have_position = true;
  fb.position_time_ns = 100 * kMs - 2'500'000;  // 2.5 ms
  ages.update(100 * kMs, fb, theta_at(100 * kMs - 700'000));
  EXPECT_EQ(ages.drive_status_age_ns(), 300'000);
  EXPECT_EQ(ages.drive_position_age_ns(), 2'500'000);
  EXPECT_EQ(ages.theta_age_ns(), 700'000);
  EXPECT_EQ(ages.theta_extra_periods(), 0);  // within the last period: what the estimator assumes
  EXPECT_EQ(ages.late_theta_samples(), 0u);
}

TEST(FeedbackAges, ExtraDelayFlipsAtWholePeriods) {
  FeedbackAges ages(kMs);
  const drivers::DriveFeedback none;
  const std::int64_t now = 500 * kMs;
  ages.update(now, none, theta_at(now - kMs));  // exactly one period old: still the assumed one
  EXPECT_EQ(ages.theta_extra_periods(), 0);
  ages.update(now, none, theta_at(now - kMs - 1));  // a nanosecond more: one period late
  EXPECT_EQ(ages.theta_extra_periods(), 1);
  EXPECT_EQ(ages.late_theta_samples(), 1u);
  ages.update(now + kMs, none, theta_at(now - kMs - 1));  // the same sample a tick later
  EXPECT_EQ(ages.theta_extra_periods(), 2);
  EXPECT_EQ(ages.late_theta_samples(), 1u);  // counted once per sample
  EXPECT_EQ(ages.max_theta_extra_periods(), 2);
  ages.update(now + 2 * kMs, none, theta_at(now + 2 * kMs - 10'000));
  EXPECT_EQ(ages.theta_extra_periods(), 0);
  EXPECT_EQ(ages.max_theta_extra_periods(), 2);
}

TEST(FeedbackAges, NoFrameOrStampAfterTheTickIsAgeZero) {
  FeedbackAges ages(kMs);
  drivers::DriveFeedback fb;  // nothing received
  drivers::InclinometerReading no_data;
  ages.update(10 * kMs, fb, no_data);
  EXPECT_EQ(ages.drive_status_age_ns(), 0);
  EXPECT_EQ(ages.theta_age_ns(), 0);
  fb.have_status = true;
  fb.status_time_ns = 10 * kMs + 5'000;  // received while the tick ran, after its time
  ages.update(10 * kMs, fb, theta_at(10 * kMs + 5'000));
  EXPECT_EQ(ages.drive_status_age_ns(), 0);
  EXPECT_EQ(ages.theta_extra_periods(), 0);
}

TEST(FeedbackAges, RejectsANonPositivePeriod) {
  EXPECT_THROW(FeedbackAges(0), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::core
