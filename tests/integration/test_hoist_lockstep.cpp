// The hoist axis in the daemon's loop, on the in-process bus against crane-sim's hoist node
// (node 4: CiA 402 in cyclic synchronous velocity on the hoisting plant, the drum of the
// `hoist` section's defaults: 4096 increments per motor revolution, gear 20, drum 0.2 m, one
// fall, 1.5 m of rope at increment 0). Independent truth: crane-sim's plant (rope length and
// speed, its brake), its hoist drive's CiA 402 state, the frames on the bus, and the ramp's
// kinematics worked out by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "daemon/core/supervisor.hpp"
#include "tests/common/lockstep_events.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/sim/timeline.hpp"

namespace antisway {
namespace {

using core::EventKind;
using core::HoistState;
using core::SupervisorState;
using crane_sim::LockstepHooks;
using crane_sim::LockstepOptions;
using crane_sim::LockstepResult;

// With a hoist, the product's scheme (antisway, which plans on the rope the hoist measures): the
// paper's mpc-pid keeps its configured 1.5 m, and on a rope lowered to 2 m its controlled stop
// leaves a swing that took until 11.5 s to count as at rest (the supervisor judging it on the
// measured rope's sqrt(g / l)).
LockstepOptions hoist_options(double duration_s) {
  LockstepOptions o;
  o.scheme = control::SchemeKind::kAntisway;
  o.sim.disturbances.clear();
  o.sim.buttons.clear();
  o.sim.hoist = crane_sim::HoistSettings{};  // 1.5 m, end stops 0.5 and 5 m
  config::HoistCanConfig h;
  h.rope_length_min_m = 0.8;
  h.rope_length_max_m = 4.5;
  o.can.hoist = h;
  o.duration_s = duration_s;
  return o;
}

struct RopeTrace {
  std::vector<double> t, length_m, speed_mps;
  std::vector<bool> brake_closed;
  std::optional<double> at(double time_s) const {
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] >= time_s) return length_m[i];
    }
    return std::nullopt;
  }
  bool brake_closed_at(double time_s) const {
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] >= time_s) return brake_closed[i];
    }
    return false;
  }
};

// Records crane-sim's rope before every tick.
void record(LockstepOptions& o, RopeTrace& rope) {
  o.before_tick = [&rope](double t, LockstepHooks& h) {
    const sim::HoistingState& s = h.sim.hoist_plant().plant().state();
    rope.t.push_back(t);
    rope.length_m.push_back(s.rope_length_m);
    rope.speed_mps.push_back(s.rope_speed_mps);
    rope.brake_closed.push_back(s.brake_closed);
  };
}

std::optional<double> hoist_event(const LockstepResult& r, std::uint32_t code,
                                  const char* reason_part = nullptr) {
  return test::first_event(r, [&](const core::CoreEvent& e) {
    return e.kind == EventKind::kHoist && e.code == code &&
           (!reason_part || std::strstr(e.reason, reason_part) != nullptr);
  });
}

using test::entered;

// Lowering for 2 s from rest: 0.5 m/s^2 to 0.5 m/s in 1 s (0.25 m), 1 s at 0.5 m/s (0.5 m), and
// after the release 1 s back to rest (0.25 m): 1 m in all, 1.5 m -> 2.5 m.
TEST(HoistLockstep, TheHoistIsCommissionedEnabledAndLowersOnItsButton) {
  LockstepOptions o = hoist_options(8.0);
  o.sim.hoist_buttons = {{false, 2.0, 4.0}};
  RopeTrace rope;
  record(o, rope);
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  ASSERT_EQ(r.reports.size(), 4u) << "drive, inclinometer, I/O module and hoist";
  EXPECT_EQ(r.reports.back().node, 4);
  EXPECT_TRUE(hoist_event(r, 3).has_value()) << "the hoist was enabled";
  ASSERT_TRUE(rope.at(1.9).has_value());
  EXPECT_NEAR(*rope.at(1.9), 1.5, 0.002) << "held before the press";
  EXPECT_NEAR(rope.length_m.back(), 2.5, 0.03);
  EXPECT_NEAR(rope.speed_mps.back(), 0.0, 0.005);
  EXPECT_NEAR(r.health.hoist.rope_length_m, rope.length_m.back(), 0.002)
      << "the daemon's rope from the drive's position";
  EXPECT_TRUE(r.health.hoist.rope_valid);
  EXPECT_EQ(r.health.hoist.state, HoistState::kEnabled);
  EXPECT_NE(r.final_state, SupervisorState::kFault);
  const double peak = *std::max_element(rope.speed_mps.begin(), rope.speed_mps.end());
  EXPECT_NEAR(peak, 0.5, 0.02);
}

// Lifting until the soft limit: the hook stops at 0.8 m (the drive's end stop is at 0.5 m), one
// log line when the reference starts to brake for it and one when the button is released.
TEST(HoistLockstep, TheUpperSoftLimitStopsTheHookBeforeTheEndStop) {
  LockstepOptions o = hoist_options(7.0);
  o.sim.hoist_buttons = {{true, 1.0, 6.5}};
  RopeTrace rope;
  record(o, rope);
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_TRUE(hoist_event(r, 1, "upper soft limit").has_value());
  const double lowest = *std::min_element(rope.length_m.begin(), rope.length_m.end());
  EXPECT_GE(lowest, 0.8 - 0.01);
  EXPECT_NEAR(rope.length_m.back(), 0.8, 0.01);
  EXPECT_NE(r.final_state, SupervisorState::kFault);
  // Released at the limit: the reference no longer presses against it (one more line).
  const std::optional<double> left = hoist_event(r, 2, "left the soft limit");
  ASSERT_TRUE(left.has_value());
  EXPECT_NEAR(*left, 6.5, 0.002);
  EXPECT_EQ(r.health.hoist.limit, control::HoistLimit::kNone);
}

// The hoist drive silent while lowering: the hoist faults on its missing feedback (20 ms and as
// many SYNCs), the travel stops and faults, the hoist gets disable voltage and its brake holds.
TEST(HoistLockstep, ASilentHoistDriveFaultsTheCraneAndItsBrakeHolds) {
  LockstepOptions o = hoist_options(8.0);
  o.sim.hoist_buttons = {{false, 1.0, 7.0}};
  crane_sim::FaultInjection f;
  f.device = crane_sim::SimDevice::kHoist;
  f.kind = crane_sim::FaultKind::kSilent;
  f.at_s = 3.0;
  o.sim.faults = {f};
  RopeTrace rope;
  record(o, rope);
  std::vector<std::pair<double, std::uint16_t>> hoist_controlwords;
  o.on_frame = [&](const drivers::CanFrame& fr, const std::string& sender, double t) {
    if (sender == "daemon" && fr.id == 0x204 && t >= 3.0) {
      hoist_controlwords.emplace_back(t, static_cast<std::uint16_t>(fr.data[0] | fr.data[1] << 8));
    }
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  const std::optional<double> t_fault = hoist_event(r, 0, "hoist feedback lost");
  ASSERT_TRUE(t_fault.has_value());
  EXPECT_GE(*t_fault - 3.0, 0.020);
  EXPECT_LE(*t_fault - 3.0, 0.023);
  EXPECT_EQ(r.final_state, SupervisorState::kFault);
  EXPECT_TRUE(entered(r, SupervisorState::kFault).has_value());
  ASSERT_FALSE(hoist_controlwords.empty());
  EXPECT_EQ(hoist_controlwords.back().second, 0x0000) << "disable voltage: the brake holds";
  EXPECT_TRUE(rope.brake_closed.back());
  EXPECT_NEAR(rope.speed_mps.back(), 0.0, 1e-6);
  // It was lowering at 0.5 m/s: it stops within a few centimetres of where the silence began.
  const double at_fault = *rope.at(3.0);
  EXPECT_LT(rope.length_m.back() - at_fault, 0.1);
  std::printf(
      "FAULT-ROW hoist drive silent while lowering at 0.5 m/s: fault %.0f ms; rope %.3f m at the "
      "silence, %.3f m held by the brake\n",
      (*t_fault - 3.0) * 1e3, at_fault, rope.length_m.back());
}

// A hoist drive fault (EMCY 0x2310 over-current, statusword bit 3) while lowering and the
// travel cruising: the travel's controlled stop (sway-free), then fault; the hoist drive's own
// fault reaction and brake hold the load. The operator's reset, once the drive's fault is gone,
// enables both again and the hoist lowers on the next press.
TEST(HoistLockstep, AHoistDriveFaultStopsTheTravelAndTheResetEnablesBothAgain) {
  LockstepOptions o = hoist_options(16.0);
  o.sim.buttons = {{true, 1.0, 6.0}, {true, 12.0, 14.0}};
  o.sim.hoist_buttons = {{false, 2.0, 4.5}, {false, 12.0, 13.0}};
  crane_sim::FaultInjection f;
  f.device = crane_sim::SimDevice::kHoist;
  f.kind = crane_sim::FaultKind::kEmcy;
  f.emcy_code = 0x2310;
  f.at_s = 3.5;
  o.sim.faults = {f};
  RopeTrace rope;
  record(o, rope);
  const auto before = o.before_tick;
  o.before_tick = [&](double t, LockstepHooks& h) {
    before(t, h);
    if (t >= 9.0 && t < 9.0005) h.cycle.request_fault_reset();
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  const std::optional<double> t_hoist = hoist_event(r, 0);
  ASSERT_TRUE(t_hoist.has_value());
  EXPECT_LE(*t_hoist - 3.5, 0.003);
  const std::optional<double> t_stop = entered(r, SupervisorState::kStopping);
  ASSERT_TRUE(t_stop.has_value());
  EXPECT_LE(*t_stop - 3.5, 0.003) << "the travel stops at once";
  const std::optional<double> t_fault = entered(r, SupervisorState::kFault);
  ASSERT_TRUE(t_fault.has_value());
  std::printf("travel stopped and faulted at %.3f s\n", *t_fault);
  // The brake held the rope from the fault to the reset.
  const double l_fault = *rope.at(3.6), l_reset = *rope.at(8.9);
  EXPECT_NEAR(l_reset, l_fault, 0.05);
  EXPECT_TRUE(rope.brake_closed_at(8.8));
  // After the reset both drive again: the second lowering press pays out rope.
  EXPECT_GT(rope.length_m.back() - l_reset, 0.1) << r.health.last_fault_reset;
  EXPECT_EQ(r.health.hoist.state, HoistState::kEnabled);
  std::printf(
      "FAULT-ROW hoist drive fault (EMCY 0x2310) while lowering and travelling: hoist fault "
      "%.0f ms, travel stopping %.0f ms; rope %.3f m at the fault, %.3f m at the reset; after the "
      "reset %.3f m\n",
      (*t_hoist - 3.5) * 1e3, (*t_stop - 3.5) * 1e3, l_fault, l_reset, rope.length_m.back());
}

// Travel and hoist at once: a press of 1-5 s while the hoist lowers 1.5 m -> 2.5 m (1.5-3.5 s).
// The travel controller plans and filters on the rope the hoist measures: the loop's Kalman filter
// is retuned for 2.5 m (within antisway's rope_update_share, 5 %) without any swing to estimate
// it from, with mpc-pid too (the filter follows a hoist whatever the scheme); and antisway's stop
// leaves the load hanging still on the new rope.
TEST(HoistLockstep, TheTravelPlansAndFiltersOnTheMeasuredRope) {
  LockstepOptions o = hoist_options(14.0);
  o.sim.buttons = {{true, 1.0, 5.0}};
  o.sim.hoist_buttons = {{false, 1.5, 3.5}};
  RopeTrace rope;
  std::vector<double> t_s, theta_rad;
  const auto before = [&](double t, LockstepHooks& h) {
    const sim::HoistingState& s = h.sim.hoist_plant().plant().state();
    rope.t.push_back(t);
    rope.length_m.push_back(s.rope_length_m);
    rope.speed_mps.push_back(s.rope_speed_mps);
    rope.brake_closed.push_back(s.brake_closed);
    t_s.push_back(t);
    theta_rad.push_back(s.theta_rad);
  };
  o.before_tick = before;
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_NEAR(rope.length_m.back(), 2.5, 0.03);
  EXPECT_GE(r.counters.estimator_retunes, 1u);
  EXPECT_NEAR(r.health.rope_filter_m, rope.length_m.back(), 0.05 * 2.5);
  EXPECT_NE(r.final_state, SupervisorState::kFault);
  // The load's swing over the last pendulum period (2 pi sqrt(2.5 / 9.81) = 3.17 s).
  double lo = 1.0, hi = -1.0;
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (t_s[i] < 14.0 - 3.2) continue;
    lo = std::min(lo, theta_rad[i]);
    hi = std::max(hi, theta_rad[i]);
  }
  const double swing_mm = 2.5 * std::sin(0.5 * (hi - lo)) * 1000.0;
  EXPECT_LT(swing_mm, 15.0);
  std::printf(
      "HOIST-TRAVEL antisway, press 1-5 s, lowering 1.5 -> %.3f m: filter rope %.3f m, "
      "%llu retunes, swing after the stop %.1f mm\n",
      rope.length_m.back(), r.health.rope_filter_m,
      static_cast<unsigned long long>(r.counters.estimator_retunes), swing_mm);
  o.scheme = control::SchemeKind::kMpcPid;
  const LockstepResult paper = crane_sim::run_lockstep(o);
  EXPECT_NEAR(paper.health.rope_filter_m, 2.5, 0.05 * 2.5);
}

// Without a hoist section nothing of the hoist runs: no frame to 0x204, three nodes
// commissioned, the health says no hoist.
TEST(HoistLockstep, WithoutAHoistSectionNothingOfTheHoistRuns) {
  LockstepOptions o;
  o.duration_s = 3.0;
  bool hoist_frame = false;
  o.on_frame = [&](const drivers::CanFrame& fr, const std::string& sender, double) {
    if (sender == "daemon" && fr.id == 0x204) hoist_frame = true;
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_EQ(r.reports.size(), 3u);
  EXPECT_FALSE(hoist_frame);
  EXPECT_FALSE(r.health.hoist.present);
}

}  // namespace
}  // namespace antisway
