// RtCycle on the in-process bus with the test playing the three nodes frame by frame: the tick
// makes no heap allocation (common/rt/alloc_counter hooks), sends RPDO1 before SYNC every tick,
// and its RPDO1 follows the CiA 402 CST mapping (controlword u16 + target torque i16).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "common/rt/spsc_queue.hpp"
#include "control/controller_scheme.hpp"
#include "control/state_estimator.hpp"
#include "daemon/config/can_config.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/config/controller_config.hpp"
#include "daemon/core/inline_mpc.hpp"
#include "daemon/core/mpc_stage.hpp"
#include "daemon/core/rt_cycle.hpp"
#include "drivers/can/inproc_bus.hpp"

namespace antisway::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;

drivers::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  drivers::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

// RtCycle with the paper's controller on the in-process bus; the test plays the nodes on `nodes`.
// crane-sim's scaling: rated torque 5000 mNm, slope resolution 0.01 deg.
struct CycleRig {
  static config::CanConfig can_config() {
    config::CanConfig can;
    can.drive.rated_torque_from_device = false;
    can.drive.scaling.rated_torque_mnm = 5000;
    can.inclinometer.resolution_mdeg = 10;
    return can;
  }
  static RtCycleConfig cycle_config(const config::CanConfig& can,
                                    const config::ControllerConfig& cc, int debounce_samples,
                                    bool catch_up = true) {
    RtCycleConfig rc;
    rc.catch_up_late_ticks = catch_up;
    rc.drive = config::drive_config(can);
    rc.inclinometer = config::inclinometer_config(can);
    rc.inputs = config::cia401_inputs_config(can);
    if (debounce_samples > 0) rc.inputs.debounce_samples = debounce_samples;
    rc.plan.model = cc.scheme.mpc.model;
    return rc;
  }
  explicit CycleRig(int debounce_samples = 0, bool catch_up = true)
      : cc(config::paper_controller_config()),
        daemon(bus.attach("daemon")),
        nodes(bus.attach("nodes")),
        scheme(make_reset_scheme(cc)),
        estimator(cc.estimator),
        stage(*scheme),
        mpc(stage, 24),
        events(queue),
        supervisor({}, &events),
        cycle(cycle_config(can_config(), cc, debounce_samples, catch_up), *daemon, *scheme,
              estimator, supervisor, mpc, mpc, events) {}
  static std::unique_ptr<control::ControllerScheme> make_reset_scheme(
      const config::ControllerConfig& c) {
    auto s = control::make_scheme(c.scheme);
    s->reset(control::State::Zero());
    return s;
  }
  void drain() {
    drivers::CanFrame f;
    while (nodes->receive(f)) {
    }
    CoreEvent e;
    while (queue.pop(e)) {
    }
  }

  const config::ControllerConfig cc;
  drivers::InprocBus bus;
  std::unique_ptr<drivers::InprocBus::Endpoint> daemon;
  std::unique_ptr<drivers::InprocBus::Endpoint> nodes;
  std::unique_ptr<control::ControllerScheme> scheme;
  control::StateEstimator estimator;
  MpcStage stage;
  InlineMpc mpc;
  rt::SpscQueue<CoreEvent, 256> queue;
  QueueEventSink<rt::SpscQueue<CoreEvent, 256>> events;
  Supervisor supervisor;
  RtCycle cycle;
};

TEST(RtCycle, TickAllocatesNothingAndSendsRpdoThenSync) {
  if (rt::alloc_counter::coverage() == rt::alloc_counter::Coverage::kNone) GTEST_SKIP();
  CycleRig rig(1);
  auto& nodes = rig.nodes;
  auto& cycle = rig.cycle;
  auto& supervisor = rig.supervisor;
  auto& queue = rig.queue;
  const config::ControllerConfig& cc = rig.cc;
  supervisor.begin_commissioning(0);
  supervisor.commissioning_finished(0, true, "ok");

  std::uint64_t allocations = 0;
  int rpdo_then_sync = 0;
  for (int k = 0; k < 3000; ++k) {
    // The nodes' TPDOs of the last SYNC: Operation enabled (0x1637), at rest, forward button.
    nodes->send(frame(0x181, {0x37, 0x16, 0, 0, 0, 0}));
    nodes->send(frame(0x281, {0, 0, 0, 0, 0, 0}));
    nodes->send(frame(0x182, {0, 0}));
    nodes->send(frame(0x183, {k > 100 ? std::uint8_t{1} : std::uint8_t{0}}));
    {
      rt::alloc_counter::Scope scope;
      cycle.tick((k + 1) * kMs);
      allocations += scope.allocations();
    }
    drivers::CanFrame a, b;
    ASSERT_TRUE(nodes->receive(a));
    ASSERT_TRUE(nodes->receive(b));
    if (a.id == 0x201 && a.len == 4 && b.id == 0x080 && b.len == 0) ++rpdo_then_sync;
    while (nodes->receive(a)) {
    }  // master heartbeat
    CoreEvent e;
    while (queue.pop(e)) {
    }
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(rpdo_then_sync, 3000);
  EXPECT_EQ(supervisor.state(), SupervisorState::kOperating);
  // The forward button (bit 0 of 0x6000:01) gives the reference +alpha (6).
  EXPECT_DOUBLE_EQ(cycle.output().reference_mps, cc.reference_speed_mps);
  EXPECT_EQ(cycle.output().controlword, drivers::cia402::controlword::kEnableOperation);
}

// The loop's period count follows its timer's grid: ticks at 1, 2, 3 ms count one period each; a
// tick at 6.3 ms (slots 4 and 5 missed) three, caught up; one at 7.6 ms (0.6 ms late in its own
// slot) one; one at 58 ms (50 periods) is capped at max_catch_up_periods for the catch-up but
// counts them all. The output's tick is the period count: 0 at the first tick.
TEST(RtCycle, LateTicksCountThePeriodsOfTheTimersGrid) {
  CycleRig rig(1);
  rig.supervisor.begin_commissioning(0);
  rig.supervisor.commissioning_finished(0, true, "ok");
  struct At {
    std::int64_t ns;
    std::uint64_t tick, late_ticks, caught_up;
  };
  const At ticks[] = {{1 * kMs, 0, 0, 0},           {2 * kMs, 1, 0, 0},
                      {3 * kMs, 2, 0, 0},           {6 * kMs + 300'000, 5, 1, 2},
                      {7 * kMs + 600'000, 6, 1, 2}, {8 * kMs, 7, 1, 2},
                      {58 * kMs, 57, 2, 2 + 47}};
  for (const At& a : ticks) {
    rig.cycle.tick(a.ns);
    rig.drain();
    EXPECT_EQ(rig.cycle.output().tick, a.tick) << a.ns;
    EXPECT_EQ(rig.cycle.counters().late_ticks, a.late_ticks) << a.ns;
    EXPECT_EQ(rig.cycle.counters().caught_up_periods, a.caught_up) << a.ns;
  }
  EXPECT_EQ(rig.cycle.counters().ticks, 7u);
}

// rt.catch_up_late_ticks: false (a plant that steps once per SYNC): every tick is one period.
TEST(RtCycle, WithoutCatchUpEveryTickCountsOnePeriod) {
  CycleRig rig(1, false);
  rig.supervisor.begin_commissioning(0);
  rig.supervisor.commissioning_finished(0, true, "ok");
  const std::int64_t at_ns[] = {1 * kMs, 2 * kMs, 6 * kMs + 300'000, 58 * kMs};
  std::uint64_t expected_tick = 0;
  for (const std::int64_t ns : at_ns) {
    rig.cycle.tick(ns);
    rig.drain();
    EXPECT_EQ(rig.cycle.output().tick, expected_tick++) << ns;
  }
  EXPECT_EQ(rig.cycle.counters().late_ticks, 0u);
  EXPECT_EQ(rig.cycle.counters().caught_up_periods, 0u);
}

// The drive's two TPDOs of one SYNC may straddle the tick (seen in the loaded test VM): TPDO1
// (statusword, velocity) before it, TPDO2 (position, torque) after. The tick must not correct the
// estimate with the period-old position of the TPDO2 before: at 1 m/s it is 1 mm behind, 300
// times the position noise, and the filter would turn it into a jump of the velocity estimate.
// The cart runs at a constant 1 m/s; one SYNC's TPDO2 comes late, together with the next one.
TEST(RtCycle, DriveTpdosStraddlingTheTickLeaveTheEstimateSmooth) {
  CycleRig rig;
  auto& nodes = rig.nodes;
  auto& cycle = rig.cycle;

  // 4096 counts per motor revolution, gear 10, wheel 0.05 m: 130379.7 counts per metre.
  const double counts_per_m = 4096.0 * 10.0 / (2.0 * 3.14159265358979323846 * 0.05);
  const double v_mps = 1.0;
  auto le32 = [](std::int32_t v, std::size_t i) {
    return static_cast<std::uint8_t>(static_cast<std::uint32_t>(v) >> (8 * i));
  };
  auto tpdo1 = [&] {
    const auto vel = static_cast<std::int32_t>(std::lround(v_mps * counts_per_m));
    return frame(0x181, {0x37, 0x16, le32(vel, 0), le32(vel, 1), le32(vel, 2), le32(vel, 3)});
  };
  // Torque actual 0: the force the drive applied (the filter's d takes up the friction).
  auto tpdo2 = [&](int k) {
    const auto pos = static_cast<std::int32_t>(std::lround(v_mps * 0.001 * k * counts_per_m));
    return frame(0x281, {le32(pos, 0), le32(pos, 1), le32(pos, 2), le32(pos, 3), 0, 0});
  };
  constexpr int kLate = 3000;  // the SYNC whose TPDO2 comes after the tick
  double worst_before = 0.0, worst_after = 0.0;
  for (int k = 0; k < kLate + 200; ++k) {
    nodes->send(tpdo1());
    if (k == kLate + 1) nodes->send(tpdo2(k - 1));  // late, then the current one
    if (k != kLate) nodes->send(tpdo2(k));
    nodes->send(frame(0x182, {0, 0}));
    nodes->send(frame(0x183, {0}));
    cycle.tick((k + 1) * kMs);
    rig.drain();
    const double error = std::abs(cycle.output().state_used[control::kCartVel] - v_mps);
    if (k >= kLate - 500 && k < kLate) worst_before = std::max(worst_before, error);
    if (k >= kLate) worst_after = std::max(worst_after, error);
  }
  // Converged at the steady speed (the encoder's quantisation leaves about 1e-5 m/s), and the
  // straddling SYNC moves the estimate by less than 0.2 mm/s; taking the period-old position
  // moved it by 1.6 mm/s (measured before the fix), and the error grows with the cycle.
  EXPECT_LT(worst_before, 2e-4);
  EXPECT_LT(worst_after, 2e-4) << "before the late TPDO2: " << worst_before;
  EXPECT_EQ(cycle.counters().stale_feedback_ticks, 1u);
}

}  // namespace
}  // namespace antisway::core
