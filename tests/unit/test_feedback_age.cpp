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

// The estimator's age: ticks at 100 ms (period 1 ms); the answer to the SYNC of the last tick
// (99 ms) arrives 0.1 to 0.9 ms after it, or right after it while this tick woke 0.3 ms late.
TEST(PeriodsOld, AnAnswerToTheLastSyncIsZeroEachEarlierSyncOneMore) {
  const std::int64_t now = 100 * kMs;
  const auto at = [](std::int64_t ns) { return static_cast<std::uint64_t>(ns); };
  EXPECT_EQ(periods_old(now, at(99 * kMs + 100'000), kMs), 0);
  EXPECT_EQ(periods_old(now, at(99 * kMs + 900'000), kMs), 0);
  EXPECT_EQ(periods_old(now + 300'000, at(99 * kMs + 10'000), kMs), 0);
  EXPECT_EQ(periods_old(now, at(99 * kMs), kMs), 0);            // the lockstep harness's
  EXPECT_EQ(periods_old(now, at(98 * kMs + 100'000), kMs), 1);  // the SYNC before
  EXPECT_EQ(periods_old(now, at(95 * kMs + 100'000), kMs), 4);  // 4 periods before that
  EXPECT_EQ(periods_old(now, 0, kMs), 0);                       // nothing received yet
  EXPECT_EQ(periods_old(now, at(now + 5'000), kMs), 0);         // received during the tick
}

TEST(FeedbackAges, RejectsANonPositivePeriod) {
  EXPECT_THROW(FeedbackAges(0), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::core
