// The daemon's logic against crane-sim in lockstep (in-process bus) when the inclinometer's
// answers straddle the tick: its slope of a SYNC reaches the loop only on the tick after the
// drive's answers to the same SYNC (a sensor answering late in the period on a loaded bus). The
// frames carry their send time as receive stamps; the slope's was received before the last SYNC
// went out, so it answers the SYNC before (SlopeAge), and the estimator compares it with its
// estimate of the angle one period further back. Independent truth: the same press with every
// answer on time; and the run whose estimator has no history for ages (max_theta_age_steps 0: a
// slope a SYNC old is not used), for comparison.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>

#include "tools/crane_sim/lockstep_harness.hpp"

namespace antisway {
namespace {

// CiA 301's default COB-ID of TPDO1: 0x180 + node id; crane-sim's inclinometer is node 2.
constexpr std::uint32_t kInclinometerTpdo1 = 0x180 + 2;

struct Outcome {
  double residual_sway_deg = 0.0;  // the largest angle in the last 2 s
  double max_sway_deg = 0.0;
  double overshoot_mps = 0.0;  // beyond the operator's 1 m/s while the button is held
  bool fault = false;
  core::AxisCounters axis{};
};

// A press of 1 m/s from 1 s to 7 s, 14 s of plant time (test_late_ticks_lockstep's).
Outcome run(control::SchemeKind scheme, std::function<bool(std::uint64_t)> straddles,
            int max_age_steps = control::EstimatorConfig{}.max_theta_age_steps) {
  crane_sim::LockstepOptions o;
  o.sim.disturbances.clear();
  o.sim.buttons = {{true, 1.0, 7.0}};
  o.duration_s = 14.0;
  o.scheme = scheme;
  o.controller.estimator.max_theta_age_steps = max_age_steps;
  if (straddles) {
    o.hold_answer = [straddles](const drivers::CanFrame& f, std::uint64_t tick) {
      return f.id == kInclinometerTpdo1 && straddles(tick);
    };
  }
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  Outcome out;
  double residual = 0.0, peak = 0.0;
  for (const ctl::TraceRow& row : r.trace) {
    if (row.t_s > 2.0 && row.t_s < 7.0) {
      out.overshoot_mps = std::max(out.overshoot_mps, row.cart_vel_mps - 1.0);
    }
    if (row.t_s > 12.0) residual = std::max(residual, std::abs(row.theta_rad));
    peak = std::max(peak, std::abs(row.theta_rad));
  }
  out.residual_sway_deg = residual * 180.0 / M_PI;
  out.max_sway_deg = peak * 180.0 / M_PI;
  for (const core::CoreEvent& e : r.events) out.fault |= e.kind == core::EventKind::kFault;
  out.axis = r.counters;
  return out;
}

void print(const char* name, const Outcome& o) {
  std::printf(
      "%-22s residual %.3f deg, max %.3f deg, overshoot %.4f m/s, aged slopes %llu, too old %llu "
      "(max %llu SYNCs)\n",
      name, o.residual_sway_deg, o.max_sway_deg, o.overshoot_mps,
      static_cast<unsigned long long>(o.axis.aged_slopes),
      static_cast<unsigned long long>(o.axis.too_old_slopes),
      static_cast<unsigned long long>(o.axis.max_slope_age_periods));
}

class StraddlingInclinometer : public testing::TestWithParam<control::SchemeKind> {};

TEST_P(StraddlingInclinometer, EveryTickKeepsTheSwayOfTheRunOnTime) {
  const Outcome on_time = run(GetParam(), nullptr);
  const Outcome late = run(GetParam(), [](std::uint64_t) { return true; });
  const Outcome ignored = run(
      GetParam(), [](std::uint64_t) { return true; }, 0);
  print("on time", on_time);
  print("straddling, aged", late);
  print("straddling, not used", ignored);
  ASSERT_FALSE(on_time.fault);
  EXPECT_FALSE(late.fault);
  EXPECT_EQ(on_time.axis.aged_slopes, 0u);  // lockstep answers are of age 0
  EXPECT_EQ(on_time.axis.max_slope_age_periods, 0u);
  // Nearly every correction with a sample: the slope one period older than the drive's answers.
  EXPECT_GT(late.axis.aged_slopes, 10000u);
  EXPECT_EQ(late.axis.max_slope_age_periods, 1u);
  EXPECT_EQ(late.axis.too_old_slopes, 0u);
  EXPECT_LE(late.residual_sway_deg, on_time.residual_sway_deg + 0.05);
  // Measured: 0.040 against 0.203 deg (antisway), 2.189 against 2.368 (mpc-pid).
  EXPECT_LT(late.residual_sway_deg, ignored.residual_sway_deg);
  EXPECT_NEAR(late.max_sway_deg, on_time.max_sway_deg, 0.1);
  EXPECT_LE(late.overshoot_mps, on_time.overshoot_mps + 0.01);
}

// A third of the ticks (fixed seed): the age changes from tick to tick, a tick with the slope held
// has none new (the drive alone corrects), and the tick after it reads two (the newer, of age 0,
// is the reading); two held in a row leave a slope a SYNC old. Correcting with those at their age
// must not make it worse than not using them. (The samples missing on a third of the ticks cost
// the antisway scheme 0.15 deg of residual sway either way, 0.19 for 0.04 deg: not the ages'
// doing, so not compared with the run on time. Measured: overshoot 0.134 m/s with the aged
// slopes, 0.126 without, 0.154 on time: the overshoot is compared with the run on time.)
TEST_P(StraddlingInclinometer, SomeTicksAreNoWorseThanNotUsingTheOlderSlopes) {
  const Outcome on_time = run(GetParam(), nullptr);
  const auto a_third = [] {
    auto rng = std::make_shared<std::mt19937>(12);
    return [rng](std::uint64_t) { return std::uniform_int_distribution<int>(0, 2)(*rng) == 0; };
  };
  const Outcome late = run(GetParam(), a_third());
  const Outcome ignored = run(GetParam(), a_third(), 0);
  print("on time", on_time);
  print("a third straddling", late);
  print("a third, not used", ignored);
  EXPECT_FALSE(late.fault);
  // Two held in a row: the second tick's slope is a period old (the first's, read a tick late).
  EXPECT_GT(late.axis.aged_slopes, 1000u);
  EXPECT_EQ(late.axis.max_slope_age_periods, 1u);
  EXPECT_LE(late.residual_sway_deg, ignored.residual_sway_deg + 0.02);
  EXPECT_NEAR(late.max_sway_deg, ignored.max_sway_deg, 0.05);
  EXPECT_LE(late.overshoot_mps, on_time.overshoot_mps + 0.01);
}

INSTANTIATE_TEST_SUITE_P(Schemes, StraddlingInclinometer,
                         testing::Values(control::SchemeKind::kMpcPid,
                                         control::SchemeKind::kAntisway),
                         [](const testing::TestParamInfo<control::SchemeKind>& info) {
                           std::string n(control::to_string(info.param));
                           for (char& ch : n) ch = ch == '-' ? '_' : ch;
                           return n;
                         });

}  // namespace
}  // namespace antisway
