// A late loop against crane-sim in lockstep: the daemon's ticks come periods late (an overloaded
// machine, a stalled RT thread), its MPC's plans come late (a stalled MPC thread), or the
// inclinometer's reading is older than configured, while the plant runs on in real time
// (crane-sim's free run through a late tick's periods: the drive holds its last torque, or follows
// its last target velocity). Independent truth: the plant's real speed and swing, and the same
// press with the loop on time.
//
// Before the loop caught up the periods a late tick missed (the estimator's prediction, the
// scheme's PID, shaper and plan sub-steps, the rope-length estimator's samples, all counted in
// ticks), these runs showed what the loaded test VM had shown: zv-pid left 24 deg of swing with
// every tick a period late, mpc-pid 10.7 deg and antisway 32 deg in velocity mode with every tick
// four periods late, antisway overshot 1 m/s by 28 % (0.275 m/s) under random 5-30 ms stalls (the
// VM's "28 % overshoot"), and antisway in torque mode peaked at 1.305 m/s, beyond the limit and
// its margin.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "tools/crane_sim/lockstep_harness.hpp"

namespace antisway {
namespace {

using core::SupervisorState;
using drivers::cia402::Mode;

// limits.cart_velocity_max_mps (1.2) + safety.overspeed_margin_mps (0.1) of the paper's set-up.
constexpr double kSpeedBoundMps = 1.3;

struct Case {
  const char* name = "";
  Mode mode = Mode::kCyclicSynchronousTorque;
  control::SchemeKind scheme = control::SchemeKind::kMpcPid;
  std::function<int(std::uint64_t)> late_periods = nullptr;
  std::function<int(std::uint64_t)> plan_delay_periods = nullptr;
  std::optional<double> stop_at_s = std::nullopt;
  int theta_delay_samples = 0;  // crane-sim's; the daemon's estimator assumes none
  std::vector<crane_sim::FaultInjection> faults = {};
  unsigned rpdo1_deadline_ms = 0;  // drive.rpdo1_deadline_ms (0: none, the code's default)
};

struct Outcome {
  crane_sim::LockstepResult r;
  double peak_speed_mps = 0.0;
  double overshoot_mps = 0.0;      // beyond the operator's 1 m/s while the button is held
  double residual_sway_deg = 0.0;  // the largest angle in the last 2 s
  double stop_distance_m = 0.0;    // from the stop request (if any) to the end
  std::optional<double> fault_s;
  std::string fault_reason;
  std::uint64_t late_ticks = 0;
};

// A press of 1 m/s from 1 s to 7 s, 14 s of plant time.
Outcome run(const Case& c) {
  crane_sim::LockstepOptions o;
  o.sim.disturbances.clear();
  o.sim.buttons = {{true, 1.0, 7.0}};
  o.sim.sensors.theta.delay_samples = c.theta_delay_samples;
  o.sim.faults = c.faults;
  o.duration_s = 14.0;
  o.can.drive.mode = c.mode;
  o.can.drive.rpdo1_deadline_ms = c.rpdo1_deadline_ms;
  o.scheme = c.scheme;
  o.late_periods = c.late_periods;
  o.plan_delay_periods = c.plan_delay_periods;
  o.stop_at_s = c.stop_at_s;
  Outcome out;
  out.r = crane_sim::run_lockstep(o);
  out.peak_speed_mps = out.r.peak_cart_speed_mps;
  double sway_max = 0.0;
  std::optional<double> stop_x;
  for (const ctl::TraceRow& row : out.r.trace) {
    if (row.t_s > 2.0 && row.t_s < 7.0) {
      out.overshoot_mps = std::max(out.overshoot_mps, row.cart_vel_mps - 1.0);
    }
    if (row.t_s > 12.0) sway_max = std::max(sway_max, std::abs(row.theta_rad));
    if (c.stop_at_s && !stop_x && row.t_s >= *c.stop_at_s) stop_x = row.cart_pos_m;
  }
  if (stop_x && !out.r.trace.empty()) out.stop_distance_m = out.r.trace.back().cart_pos_m - *stop_x;
  out.residual_sway_deg = sway_max * 180.0 / M_PI;
  for (const core::CoreEvent& e : out.r.events) {
    if (e.kind == core::EventKind::kFault && !out.fault_s) {
      out.fault_s = out.r.sim_time_at(e.time_ns);
      out.fault_reason = e.reason;
    }
  }
  out.late_ticks = out.r.counters.late_ticks;
  std::printf(
      "%-26s %s %-8s peak %.3f m/s, overshoot %.3f m/s, residual %.2f deg, stop %.3f m, "
      "late ticks %llu (+%llu periods), fault %s, final %s\n",
      c.name, c.mode == Mode::kCyclicSynchronousTorque ? "cst" : "csv",
      std::string(control::to_string(c.scheme)).c_str(), out.peak_speed_mps, out.overshoot_mps,
      out.residual_sway_deg, out.stop_distance_m, static_cast<unsigned long long>(out.late_ticks),
      static_cast<unsigned long long>(out.r.counters.caught_up_periods),
      out.fault_s ? out.fault_reason.c_str() : "-", core::to_string(out.r.final_state));
  return out;
}

// 1 % of the ticks stalled by 5-30 ms, from a fixed seed.
std::function<int(std::uint64_t)> random_stalls(unsigned seed) {
  auto rng = std::make_shared<std::mt19937>(seed);
  return [rng](std::uint64_t) {
    if (std::uniform_int_distribution<int>(0, 99)(*rng) != 0) return 0;
    return std::uniform_int_distribution<int>(5, 30)(*rng);
  };
}

struct SchemeMode {
  control::SchemeKind scheme;
  Mode mode;
};

std::string name_of(const testing::TestParamInfo<SchemeMode>& info) {
  std::string n(control::to_string(info.param.scheme));
  for (char& ch : n) ch = ch == '-' ? '_' : ch;
  return n + (info.param.mode == Mode::kCyclicSynchronousTorque ? "_torque" : "_velocity");
}

class LateLoop : public testing::TestWithParam<SchemeMode> {
 protected:
  Case make(const char* name) const {
    Case c;
    c.name = name;
    c.scheme = GetParam().scheme;
    c.mode = GetParam().mode;
    return c;
  }
};

// The same press with the loop late in every way a loaded machine makes it: the cart's speed, the
// overshoot, the swing left at the end and where the run ends are those of the loop on time.
TEST_P(LateLoop, DrivesAsTheLoopOnTime) {
  const Outcome base = run(make("on time"));
  ASSERT_FALSE(base.fault_s.has_value());
  struct Lateness {
    const char* name;
    std::function<int(std::uint64_t)> late;
  };
  const Lateness cases[] = {
      {"every tick 1 period late", [](std::uint64_t) { return 1; }},
      {"every tick 2 periods late", [](std::uint64_t) { return 2; }},
      {"every tick 4 periods late", [](std::uint64_t) { return 4; }},
      {"stalls of 5-30 ms", random_stalls(7)},
  };
  for (const Lateness& l : cases) {
    Case c = make(l.name);
    c.late_periods = l.late;
    const Outcome o = run(c);
    SCOPED_TRACE(l.name);
    EXPECT_GT(o.late_ticks, 100u);
    EXPECT_FALSE(o.fault_s.has_value()) << o.fault_reason;
    // A loop that sent no SYNC for a while got no slope for it: no inclinometer fault.
    EXPECT_FALSE(o.r.health.degraded) << o.r.health.degraded_reason;
    EXPECT_LE(o.peak_speed_mps, kSpeedBoundMps);
    EXPECT_LE(o.overshoot_mps, base.overshoot_mps + 0.03);
    EXPECT_LE(o.residual_sway_deg, base.residual_sway_deg + 0.3);
    // Ready (at rest) where the loop on time got there; else still operating (a scheme that
    // still damps the last degrees), never stopping or in fault.
    if (base.r.final_state == SupervisorState::kReady) {
      EXPECT_EQ(o.r.final_state, SupervisorState::kReady);
    } else {
      EXPECT_TRUE(o.r.final_state == SupervisorState::kReady ||
                  o.r.final_state == SupervisorState::kOperating)
          << core::to_string(o.r.final_state);
    }
  }
}

// A controlled stop (SIGTERM) among the stalls: it ends where and as the stop on time does.
TEST_P(LateLoop, ControlledStopAmongStallsEndsAsOnTime) {
  Case c = make("stop at 4 s, on time");
  c.stop_at_s = 4.0;
  const Outcome base = run(c);
  c.name = "stop at 4 s, stalls";
  c.late_periods = random_stalls(11);
  const Outcome o = run(c);
  EXPECT_GT(o.late_ticks, 50u);
  EXPECT_FALSE(o.fault_s.has_value()) << o.fault_reason;
  EXPECT_LE(o.peak_speed_mps, kSpeedBoundMps);
  EXPECT_EQ(o.r.final_state, base.r.final_state);
  EXPECT_NEAR(o.stop_distance_m, base.stop_distance_m, 0.05);
  EXPECT_LE(o.residual_sway_deg, base.residual_sway_deg + 0.3);
}

// The MPC thread stalled: plans a period late are run shifted (the cart still drives, within the
// limit); plans later than safety.max_plan_age_periods (3 x 24 ms) expire and stop the cart.
TEST_P(LateLoop, StalledMpcThreadNeverSpeedsTheCartUp) {
  if (GetParam().scheme == control::SchemeKind::kZvPid) GTEST_SKIP() << "zv-pid runs no MPC";
  Case c = make("plans 30 ms late");
  c.plan_delay_periods = [](std::uint64_t) { return 30; };
  const Outcome late = run(c);
  EXPECT_FALSE(late.fault_s.has_value()) << late.fault_reason;
  EXPECT_LE(late.peak_speed_mps, kSpeedBoundMps);
  EXPECT_GT(late.peak_speed_mps, 0.8);  // it still drives
  EXPECT_GT(late.r.counters.shifted_plan_ticks, 1000u);

  c.name = "plans 80 ms late";
  c.plan_delay_periods = [](std::uint64_t) { return 80; };
  const Outcome expired = run(c);
  EXPECT_FALSE(expired.fault_s.has_value()) << expired.fault_reason;
  EXPECT_EQ(expired.r.final_state, SupervisorState::kStopped);
  EXPECT_LT(expired.peak_speed_mps, 0.05);

  c.name = "plans stalled 200 ms at 2 s";
  c.plan_delay_periods = [](std::uint64_t t) { return t > 2000 && t < 2300 ? 200 : 0; };
  const Outcome stall = run(c);
  EXPECT_LE(stall.peak_speed_mps, kSpeedBoundMps);
  EXPECT_FALSE(stall.fault_s.has_value()) << stall.fault_reason;
  EXPECT_TRUE(stall.r.health.degraded);  // the stop ran on the open-loop fallback
  EXPECT_NE(stall.r.final_state, SupervisorState::kOperating);
}

// The inclinometer's reading older than the estimator assumes (40 ms not configured): the swing
// feedback is late, the speed stays within the limit and nothing faults.
TEST_P(LateLoop, DelayedInclinometerStaysWithinTheLimit) {
  const Outcome base = run(make("on time"));
  Case c = make("theta 40 ms late");
  c.theta_delay_samples = 40;
  const Outcome o = run(c);
  EXPECT_FALSE(o.fault_s.has_value()) << o.fault_reason;
  EXPECT_LE(o.peak_speed_mps, kSpeedBoundMps);
  EXPECT_LE(o.residual_sway_deg, base.residual_sway_deg + 1.0);
}

// The vcan finding "inclinometer out of range under load: the drive ended in switch on disabled
// and the cart never moved": with every tick late from the start (enable sequence included) the
// drive is enabled, the press drives the cart, and after the fault the open-loop fallback
// finishes the motion (on_inclinometer_fault: zv_open_loop) within the limit.
TEST_P(LateLoop, InclinometerOutOfRangeOnALateLoopDegradesAndDrives) {
  Case c = make("out of range at 2 s, late loop");
  c.late_periods = [](std::uint64_t) { return 2; };
  crane_sim::FaultInjection f;
  f.at_s = 2.0;
  f.device = crane_sim::SimDevice::kInclinometer;
  f.kind = crane_sim::FaultKind::kOutOfRange;
  c.faults = {f};
  const Outcome o = run(c);
  EXPECT_FALSE(o.fault_s.has_value()) << o.fault_reason;
  EXPECT_TRUE(o.r.health.degraded);
  EXPECT_GT(o.peak_speed_mps, 0.95);
  EXPECT_LE(o.peak_speed_mps, kSpeedBoundMps);
  EXPECT_NE(o.r.final_statusword & 0x004F, 0x0040) << "the drive ended in switch on disabled";
}

// The vcan finding "frozen inclinometer, zv_open_loop, loaded machine: 1.55 m/s": the open-loop
// fallback takes over on a late loop (every tick two periods late, then stalls) and finishes the
// motion within the limit.
TEST_P(LateLoop, InclinometerFrozenOnALateLoopStaysWithinTheLimit) {
  crane_sim::FaultInjection f;
  f.at_s = 3.0;
  f.device = crane_sim::SimDevice::kInclinometer;
  f.kind = crane_sim::FaultKind::kFrozenSensor;
  for (int pattern = 0; pattern < 2; ++pattern) {
    Case c = make(pattern == 0 ? "frozen at 3 s, 2 periods late" : "frozen at 3 s, stalls");
    c.late_periods = pattern == 0
                         ? std::function<int(std::uint64_t)>([](std::uint64_t) { return 2; })
                         : random_stalls(5);
    c.faults = {f};
    const Outcome o = run(c);
    SCOPED_TRACE(c.name);
    EXPECT_FALSE(o.fault_s.has_value()) << o.fault_reason;
    EXPECT_TRUE(o.r.health.degraded);
    EXPECT_LE(o.peak_speed_mps, kSpeedBoundMps);
  }
}

// One stall of 150 ms while the cart accelerates (the drive holding its torque or target
// velocity all along): without an RPDO deadline the loop catches up and the cart stays within
// the limit; with drive.rpdo1_deadline_ms 50 the drive's own deadline trips (EMCY 0x8250, its
// quick stop) and the daemon faults on it, also within the limit.
TEST_P(LateLoop, LongStallStaysWithinTheLimitWithOrWithoutTheDriveDeadline) {
  for (const unsigned deadline_ms : {0u, 50u}) {
    Case c = make(deadline_ms == 0 ? "150 ms stall at 1.6 s" : "150 ms stall, deadline 50 ms");
    c.rpdo1_deadline_ms = deadline_ms;
    c.late_periods = [](std::uint64_t t) { return t == 1600 ? 150 : 0; };
    const Outcome o = run(c);
    SCOPED_TRACE(c.name);
    EXPECT_EQ(o.r.counters.late_ticks, 1u);
    EXPECT_EQ(o.r.counters.caught_up_periods, 47u);  // max_catch_up_periods 48
    EXPECT_LE(o.peak_speed_mps, kSpeedBoundMps);
    if (deadline_ms == 0) {
      EXPECT_FALSE(o.fault_s.has_value()) << o.fault_reason;
      EXPECT_FALSE(o.r.health.degraded) << o.r.health.degraded_reason;
    } else {
      ASSERT_TRUE(o.fault_s.has_value());
      EXPECT_EQ(o.fault_reason, "EMCY from the drive");
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Schemes, LateLoop,
    testing::Values(SchemeMode{control::SchemeKind::kMpcPid, Mode::kCyclicSynchronousTorque},
                    SchemeMode{control::SchemeKind::kMpcPid, Mode::kCyclicSynchronousVelocity},
                    SchemeMode{control::SchemeKind::kAntisway, Mode::kCyclicSynchronousTorque},
                    SchemeMode{control::SchemeKind::kAntisway, Mode::kCyclicSynchronousVelocity},
                    SchemeMode{control::SchemeKind::kZvPid, Mode::kCyclicSynchronousTorque},
                    SchemeMode{control::SchemeKind::kZvPid, Mode::kCyclicSynchronousVelocity},
                    SchemeMode{control::SchemeKind::kMpc, Mode::kCyclicSynchronousTorque}),
    name_of);

}  // namespace
}  // namespace antisway
