// AxisController without a bus: the test hands it drive feedback and inclinometer readings as
// plain values and checks what it would send to the drive. The scheme is a test double with a
// fixed output, so the expected forces are hand-computed: the loop averages the set-point force
// exponentially with weight 1/200 per tick, so after n ticks of a constant F the average is
// F (1 - 0.995^n), which the open-loop fallback's first tick takes over.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "daemon/config/controller_config.hpp"
#include "daemon/config/daemon_config.hpp"
#include "daemon/core/axis_controller.hpp"
#include "daemon/core/daemon_assembly.hpp"

namespace antisway::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A scheme whose output the test sets; it counts its restarts.
class FixedOutputScheme final : public control::ControllerScheme {
 public:
  control::SchemeKind kind() const override { return control::SchemeKind::kPid; }
  bool uses_mpc() const override { return false; }
  control::SolveStatus plan(const control::State&, double, control::MpcPlan&) override {
    return control::SolveStatus::kNotSolved;
  }
  control::TickOutput tick(const control::State&, double, const control::MpcPlan&, int) override {
    ++ticks;
    return output;
  }
  void reset(const control::State&) override { ++resets; }
  control::TickOutput output{0.0, 0.0, 0.0};
  int ticks = 0, resets = 0;
};

class NoPlans final : public PlanSource {
 public:
  bool take(PlanMessage&) noexcept override { return false; }
};

class LastSnapshot final : public SnapshotSink {
 public:
  void publish(const StateSnapshot& snapshot) noexcept override {
    last = snapshot;
    ++count;
  }
  StateSnapshot last{};
  int count = 0;
};

struct AxisRig {
  explicit AxisRig(drivers::cia402::Mode mode = drivers::cia402::Mode::kCyclicSynchronousTorque)
      : cc(config::paper_controller_config()),
        estimator(cc.estimator),
        axis(axis_config(mode), scheme, estimator, snapshots, plans) {}
  AxisControllerConfig axis_config(drivers::cia402::Mode mode) const {
    AxisControllerConfig c;
    c.drive_mode = mode;
    c.plan.model = cc.scheme.mpc.model;
    c.rope.nominal_length_m = cc.scheme.mpc.model.rope_length_m;
    return c;
  }
  // One tick with the drive's pair of TPDOs answering the last SYNC: feedback at `position_m`,
  // `velocity_mps`, torque actual `force_n`, and a fresh slope `theta_rad`.
  AxisOutput tick(bool run, double reference_mps = 0.0, double position_m = 0.0,
                  double velocity_mps = 0.0, double theta_rad = 0.0, double force_n = 0.0) {
    ++k;
    axis.sync_sent((k - 1) * kMs);  // the SYNC the last tick sent
    axis.drive_answered(SyncAnswers::Channel::kTpdo1);
    axis.drive_answered(SyncAnswers::Channel::kTpdo2);
    axis.slope_arrived();
    AxisMeasurements m;
    m.now_ns = k * kMs;
    m.drive.have_status = m.drive.have_position = true;
    m.drive.statusword = 0x1637;
    m.drive.position_m = position_m;
    m.drive.velocity_mps = velocity_mps;
    m.drive.force_n = force_n;
    m.theta.status = drivers::InclinometerStatus::kOk;
    m.theta.angle_rad = theta_rad;
    m.theta.time_ns = static_cast<std::uint64_t>(m.now_ns - kMs / 2);  // an answer to that SYNC
    m.inclinometer_failed = inclinometer_failed;
    last_estimate = axis.estimate(m);
    return axis.update({m.now_ns, static_cast<std::uint64_t>(k), reference_mps, run});
  }

  // The daemon's open-loop fallback with the default `safety` settings.
  control::FallbackScheme& add_fallback() {
    fallback = make_fallback(cc, config::DaemonConfig{}.safety);
    axis.set_fallback(fallback.get());
    return *fallback;
  }

  const config::ControllerConfig cc;
  FixedOutputScheme scheme;
  control::StateEstimator estimator;
  LastSnapshot snapshots;
  NoPlans plans;
  AxisController axis;
  std::unique_ptr<control::FallbackScheme> fallback;
  AxisEstimate last_estimate;
  bool inclinometer_failed = false;
  std::int64_t k = 0;
};

TEST(AxisController, EstimationStartsOnTheFirstCompleteFeedback) {
  AxisRig rig;
  AxisMeasurements m;
  m.now_ns = kMs;
  m.drive.have_status = true;  // no TPDO2 (position) yet
  m.theta.status = drivers::InclinometerStatus::kOk;
  m.theta.angle_rad = 0.02;
  EXPECT_FALSE(rig.axis.estimate(m).started);
  rig.scheme.output = {20.0, 0.0, 0.5};
  AxisOutput out = rig.axis.update({kMs, 1, 1.0, true});
  EXPECT_EQ(out.force_n, 0.0) << "no force before the estimate runs";
  EXPECT_EQ(rig.scheme.ticks, 0);

  m.now_ns = 2 * kMs;
  m.drive.have_position = true;
  m.drive.position_m = 0.25;
  m.drive.velocity_mps = 0.1;
  const AxisEstimate& e = rig.axis.estimate(m);
  ASSERT_TRUE(e.started);
  // It starts from the measurements themselves, theta_dot (never measured) at 0.
  EXPECT_DOUBLE_EQ(e.state[control::kCartPos], 0.25);
  EXPECT_DOUBLE_EQ(e.state[control::kCartVel], 0.1);
  EXPECT_DOUBLE_EQ(e.state[control::kTheta], 0.02);
  EXPECT_DOUBLE_EQ(e.state[control::kThetaDot], 0.0);
  out = rig.axis.update({2 * kMs, 2, 1.0, true});
  EXPECT_EQ(out.force_n, 20.0);
  EXPECT_EQ(rig.scheme.ticks, 1);
}

// The MPC plans from the snapshot: this tick's estimate and measurements, the force sent on the
// previous tick, the operator's reference and buttons and the supervisor's state as given.
TEST(AxisController, TheSnapshotCarriesThisTicksEstimateAndTheLastForce) {
  AxisRig rig;
  rig.scheme.output = {12.5, 0.0, 0.0};
  rig.tick(true, 0.0, 0.2, 0.0, 0.01);
  EXPECT_EQ(rig.snapshots.last.force_n, 0.0) << "nothing sent before the first tick";
  AxisMeasurements m;
  m.now_ns = 7 * kMs;
  m.drive.have_status = m.drive.have_position = true;
  m.drive.statusword = 0x1637;
  m.drive.position_m = 0.2;
  m.drive.velocity_mps = 0.05;
  m.theta.status = drivers::InclinometerStatus::kOk;
  m.theta.angle_rad = 0.01;
  const control::State x = rig.axis.estimate(m).state;
  AxisDemand d;
  d.now_ns = 7 * kMs;
  d.tick = 6;
  d.reference_mps = 1.0;
  d.run_scheme = true;
  d.forward = true;
  d.supervisor = SupervisorState::kOperating;
  rig.axis.update(d);
  const StateSnapshot& s = rig.snapshots.last;
  EXPECT_EQ(rig.snapshots.count, 2);
  EXPECT_EQ(s.tick, 6u);
  EXPECT_EQ(s.time_ns, 7 * kMs);
  EXPECT_TRUE(s.estimate_valid);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s.state[static_cast<std::size_t>(i)], x[i]);
  EXPECT_EQ(s.force_n, 12.5);
  EXPECT_EQ(s.reference_mps, 1.0);
  EXPECT_EQ(s.measured_position_m, 0.2);
  EXPECT_EQ(s.measured_velocity_mps, 0.05);
  EXPECT_EQ(s.measured_theta_rad, 0.01);
  EXPECT_TRUE(s.theta_ok);
  EXPECT_TRUE(s.forward);
  EXPECT_FALSE(s.backward);
  EXPECT_EQ(s.statusword, 0x1637);
  EXPECT_EQ(s.supervisor, SupervisorState::kOperating);
  EXPECT_DOUBLE_EQ(s.rope_length_m, 1.5) << "the configured rope until one is estimated";
}

// CST sends the scheme's force; CSV its velocity reference with the feedforward as torque
// offset; without the supervisor's run_scheme both are zero.
TEST(AxisController, DriveModeChoosesWhatGoesToTheDrive) {
  AxisRig cst;
  cst.scheme.output = {20.0, 5.0, 0.7};
  AxisOutput out = cst.tick(true);
  EXPECT_EQ(out.force_n, 20.0);
  EXPECT_EQ(out.velocity_reference_mps, 0.0);
  EXPECT_EQ(out.force_ff_n, 5.0);
  AxisRig csv(drivers::cia402::Mode::kCyclicSynchronousVelocity);
  csv.scheme.output = {20.0, 5.0, 0.7};
  out = csv.tick(true);
  EXPECT_EQ(out.force_n, 5.0);
  EXPECT_EQ(out.velocity_reference_mps, 0.7);
  out = csv.tick(false);
  EXPECT_EQ(out.force_n, 0.0);
  EXPECT_EQ(out.velocity_reference_mps, 0.0);
}

TEST(AxisController, ANonFiniteSetPointNeverLeavesTheAxis) {
  AxisRig rig(drivers::cia402::Mode::kCyclicSynchronousVelocity);
  rig.scheme.output = {0.0, kNaN, 0.7};
  const AxisOutput out = rig.tick(true, 0.0, 0.0, 0.4);
  EXPECT_TRUE(out.nonfinite);
  EXPECT_EQ(out.force_n, 0.0);
  EXPECT_EQ(out.velocity_reference_mps, 0.4) << "CSV: the measured velocity, no step";
  EXPECT_EQ(out.force_ff_n, 0.0);
  EXPECT_EQ(rig.axis.counters().nonfinite_caught, 1u);
  EXPECT_EQ(rig.axis.last_force_n(), 0.0);
}

// The filter guards its inputs (a non-finite force or position is skipped), but absurd finite
// readings (a corrupted position near DBL_MAX) overflow its arithmetic: the estimate turns
// non-finite, and the axis restarts the filter from that tick's measurements.
TEST(AxisController, ANonFiniteEstimateRestartsTheFilterFromTheMeasurements) {
  AxisRig rig;
  for (int i = 0; i < 10; ++i) rig.tick(false);
  EXPECT_FALSE(rig.last_estimate.restarted);
  constexpr double kHuge = 1.7e308;
  int ticks = 0;
  while (!rig.last_estimate.restarted && ticks < 10) {
    rig.tick(false, 0.0, kHuge, -kHuge, 0.01);
    ++ticks;
  }
  ASSERT_TRUE(rig.last_estimate.restarted) << "no overflow in " << ticks << " ticks";
  EXPECT_EQ(rig.axis.counters().estimator_resets, 1u);
  EXPECT_EQ(rig.last_estimate.state[control::kCartPos], kHuge);
  EXPECT_EQ(rig.last_estimate.state[control::kCartVel], -kHuge);
  EXPECT_DOUBLE_EQ(rig.last_estimate.state[control::kTheta], 0.01);
  EXPECT_EQ(rig.last_estimate.state[control::kThetaDot], 0.0);
  EXPECT_TRUE(rig.estimator.state().allFinite()) << "the filter itself was reset";
}

TEST(AxisController, TheFallbackTakesOverBumplesslyWhenTheInclinometerFailed) {
  AxisRig rig;
  rig.add_fallback();
  constexpr double kForceN = 20.0;
  constexpr int kTicks = 1000;
  rig.scheme.output = {kForceN, 0.0, 0.0};
  for (int i = 0; i < kTicks; ++i) rig.tick(true);
  EXPECT_FALSE(rig.axis.degraded());

  rig.axis.request_fallback("inclinometer heartbeat lost");
  const int scheme_ticks = rig.scheme.ticks;
  AxisOutput out = rig.tick(true);
  ASSERT_NE(out.fallback_engaged, nullptr);
  EXPECT_STREQ(out.fallback_engaged, "inclinometer heartbeat lost");
  EXPECT_TRUE(rig.axis.degraded());
  EXPECT_STREQ(rig.axis.degraded_reason(), "inclinometer heartbeat lost");
  EXPECT_EQ(rig.scheme.ticks, scheme_ticks) << "the fallback drives, not the scheme";
  // 20 N (1 - 0.995^1000) = 19.867 N: the force of the last 0.2 s, not a step.
  EXPECT_NEAR(out.force_n, kForceN * (1.0 - std::pow(0.995, kTicks)), 1e-9);
  EXPECT_FALSE(rig.axis.scheme_at_rest().has_value()) << "the fallback has no at-rest rule";
  out = rig.tick(true);
  EXPECT_EQ(out.fallback_engaged, nullptr) << "engaged once";
  EXPECT_EQ(rig.axis.counters().degraded_ticks, 2u);
}

// Told while the scheme does not run (the supervisor stopped it): pending until it runs; the
// force average restarts at 0 while it does not, so the fallback starts from no force.
TEST(AxisController, TheFallbackWaitsForTheSchemeToRun) {
  AxisRig rig;
  rig.add_fallback();
  rig.scheme.output = {20.0, 0.0, 0.0};
  for (int i = 0; i < 500; ++i) rig.tick(true);
  rig.axis.request_fallback("no usable MPC plan");
  AxisOutput out = rig.tick(false);
  EXPECT_EQ(out.fallback_engaged, nullptr);
  EXPECT_FALSE(rig.axis.degraded());
  out = rig.tick(true);
  EXPECT_STREQ(out.fallback_engaged, "no usable MPC plan");
  EXPECT_NEAR(out.force_n, 0.0, 1e-9);
}

TEST(AxisController, AfterAFaultResetTheSchemeRestartsAndTheFallbackFromRest) {
  AxisRig rig;
  rig.add_fallback();
  rig.scheme.output = {20.0, 0.0, 0.0};
  for (int i = 0; i < 300; ++i) rig.tick(true);
  rig.axis.request_fallback("inclinometer frozen");
  rig.tick(true);
  ASSERT_TRUE(rig.axis.degraded());

  // The inclinometer still fails: the fallback engages again, now from rest (no force).
  rig.axis.restart_after_fault_reset(false, "inclinometer frozen");
  EXPECT_FALSE(rig.axis.degraded());
  AxisOutput out = rig.tick(true);
  EXPECT_STREQ(out.fallback_engaged, "inclinometer frozen");
  EXPECT_NEAR(out.force_n, 0.0, 1e-9);
  EXPECT_EQ(rig.scheme.resets, 0);

  // Healthy again: the scheme drives, restarted at rest.
  rig.axis.restart_after_fault_reset(true, "");
  EXPECT_FALSE(rig.axis.degraded());
  EXPECT_STREQ(rig.axis.degraded_reason(), "");
  out = rig.tick(true);
  EXPECT_EQ(out.fallback_engaged, nullptr);
  EXPECT_EQ(rig.scheme.resets, 1);
  EXPECT_EQ(out.force_n, 20.0);
}

// Without a fallback the axis cannot degrade: a request changes nothing.
TEST(AxisController, WithoutAFallbackARequestChangesNothing) {
  AxisRig rig;
  rig.scheme.output = {20.0, 0.0, 0.0};
  rig.axis.request_fallback("inclinometer out of range");
  const AxisOutput out = rig.tick(true);
  EXPECT_EQ(out.fallback_engaged, nullptr);
  EXPECT_FALSE(rig.axis.degraded());
  EXPECT_EQ(out.force_n, 20.0);
}

// A filter retuned for another rope (EstimatorRetuner on the MPC thread) is taken over with the
// estimate as it stands; the fallback's shaper follows while the fallback does not drive.
TEST(AxisController, ARetunedFilterIsTakenOverWithTheEstimate) {
  AxisRig rig;
  control::FallbackScheme& fallback = rig.add_fallback();
  EstimatorHandover handover(&rig.estimator);
  rig.axis.set_estimator_handover(&handover);
  for (int i = 0; i < 50; ++i) rig.tick(false, 0.0, 0.1, 0.0, 0.01);
  const control::State before = rig.estimator.state();

  control::EstimatorConfig longer = rig.cc.estimator;
  longer.model.rope_length_m = 2.0;
  auto filter = std::make_unique<control::StateEstimator>(longer);
  control::StateEstimator* offered = filter.get();
  ASSERT_TRUE(handover.offer(filter, 2.0));
  // The take-over happens before this tick's prediction, so the new filter continues from the
  // old one's estimate: its first predict/correct starts where the old filter stood.
  rig.tick(false, 0.0, 0.1, 0.0, 0.01);
  EXPECT_EQ(rig.axis.counters().estimator_retunes, 1u);
  EXPECT_DOUBLE_EQ(rig.axis.rope_filter_m(), 2.0);
  EXPECT_DOUBLE_EQ(fallback.rope_length_m(), 2.0);
  EXPECT_NEAR(offered->state()[control::kCartPos], before[control::kCartPos], 1e-3);
  EXPECT_NEAR(offered->state()[control::kTheta], before[control::kTheta], 1e-3);
  EXPECT_DOUBLE_EQ(rig.estimator.state()[control::kCartPos], before[control::kCartPos])
      << "the old filter is left as it was at the hand-over";
}

// The slope's age is the SYNC it answers, by its receive stamp against the SYNCs' send times
// (period 1 ms; the drive's pair answers the last SYNC on every tick here). Age 0: received after
// the last SYNC, also on a tick woken 0.7 ms late (the age rounded from the tick's time called
// that 1) and on a late tick after a stall; age 1: received just before the last SYNC went out
// (drained a tick late); older than the filter's history of 2: not used. The estimate is that of
// a filter given these ages by hand.
TEST(AxisController, TheSlopeIsCorrectedAtTheAgeOfTheSyncItAnswers) {
  AxisRig rig;
  control::StateEstimator reference(rig.cc.estimator);
  ASSERT_EQ(reference.max_theta_age_steps(), 2);
  std::int64_t last_sync_ns = 9 * kMs;
  const auto tick = [&](std::int64_t now_ns, int elapsed, std::int64_t slope_received_ns) {
    rig.axis.sync_sent(last_sync_ns);  // the SYNC the last tick sent
    last_sync_ns = now_ns;             // this tick's, sent as the next tick starts here
    rig.axis.drive_answered(SyncAnswers::Channel::kTpdo1);
    rig.axis.drive_answered(SyncAnswers::Channel::kTpdo2);
    rig.axis.slope_arrived();
    AxisMeasurements m;
    m.now_ns = now_ns;
    m.elapsed_periods = elapsed;
    m.drive.have_status = m.drive.have_position = true;
    m.drive.statusword = 0x1637;
    m.drive.position_m = 1e-8 * static_cast<double>(now_ns);
    m.drive.velocity_mps = 0.3;
    m.drive.force_n = 50.0;
    m.theta.status = drivers::InclinometerStatus::kOk;
    m.theta.angle_rad = 1e-9 * static_cast<double>(now_ns);
    m.theta.time_ns = static_cast<std::uint64_t>(slope_received_ns);
    rig.axis.estimate(m);
    return m;
  };
  const AxisMeasurements first = tick(10 * kMs, 1, 9 * kMs + 200'000);
  reference.reset(control::State(first.drive.position_m, 0.3, first.theta.angle_rad, 0.0));
  const auto expect = [&](const AxisMeasurements& m, int elapsed, bool theta_used, int age) {
    reference.predict(50.0);
    reference.correct(m.drive.position_m, 0.3, m.theta.angle_rad, theta_used, age);
    for (int k = 1; k < elapsed; ++k) reference.predict(50.0);
    for (int i = 0; i < 4; ++i) {
      EXPECT_DOUBLE_EQ(rig.estimator.state()(i), reference.state()(i))
          << "state " << i << " at " << m.now_ns;
    }
  };
  expect(tick(11 * kMs, 1, 10 * kMs + 200'000), 1, true, 0);            // on time
  expect(tick(12 * kMs + 700'000, 1, 11 * kMs + 200'000), 1, true, 0);  // woken 0.7 ms late
  expect(tick(16 * kMs + 700'000, 4, 12 * kMs + 900'000), 4, true, 0);  // after a 3-period stall
  EXPECT_EQ(rig.axis.counters().aged_slopes, 0u);
  expect(tick(17 * kMs + 700'000, 1, 16 * kMs + 650'000), 1, true, 1);  // before the last SYNC
  EXPECT_EQ(rig.axis.counters().aged_slopes, 1u);
  EXPECT_EQ(rig.axis.counters().max_slope_age_periods, 1u);
  // SYNCs at 17.7, 16.7 and 12.7 ms went out after it: older than the history.
  expect(tick(18 * kMs + 700'000, 1, 12 * kMs), 1, false, 0);
  EXPECT_EQ(rig.axis.counters().aged_slopes, 1u);
  EXPECT_EQ(rig.axis.counters().too_old_slopes, 1u);
  EXPECT_EQ(rig.axis.counters().max_slope_age_periods, 3u);
}

TEST(AxisController, EstimateAndUpdateAllocateNothing) {
  if (rt::alloc_counter::coverage() == rt::alloc_counter::Coverage::kNone) GTEST_SKIP();
  AxisRig rig(drivers::cia402::Mode::kCyclicSynchronousVelocity);
  rig.add_fallback();
  rig.scheme.output = {20.0, 5.0, 0.5};
  std::uint64_t allocations = 0;
  for (int i = 0; i < 2000; ++i) {
    if (i == 1000) rig.axis.request_fallback("inclinometer stale (no slope PDO in time)");
    rt::alloc_counter::Scope scope;
    rig.tick(true, 0.5, 0.0005 * i, 0.5, 0.0);
    allocations += scope.allocations();
  }
  EXPECT_TRUE(rig.axis.degraded());
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace antisway::core
