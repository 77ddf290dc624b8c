// Speed supervision against crane-sim in lockstep: a scheme that runs away (full force in torque
// mode, a velocity far beyond the limit in velocity mode) from 2 s into a press. Independent
// truth: crane-sim's plant trace (the cart's real speed). Without the guard (a margin of 5 m/s)
// the cart really runs away: that is what the guard is tested against.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "tools/crane_sim/lockstep_harness.hpp"

namespace antisway {
namespace {

using core::SupervisorState;

// From `from_tick` on, the wrapped scheme's output is replaced by a runaway.
class Runaway final : public control::ControllerScheme {
 public:
  Runaway(std::unique_ptr<control::ControllerScheme> inner, int from_tick)
      : inner_(std::move(inner)), from_tick_(from_tick) {}
  control::SchemeKind kind() const override { return inner_->kind(); }
  bool uses_mpc() const override { return inner_->uses_mpc(); }
  control::SolveStatus plan(const control::State& x, double w, control::MpcPlan& out) override {
    return inner_->plan(x, w, out);
  }
  control::TickOutput tick(const control::State& x, double w, const control::MpcPlan& plan,
                           int substep) override {
    control::TickOutput out = inner_->tick(x, w, plan, substep);
    if (ticks_++ >= from_tick_) {
      out.force_n = 5000.0;  // beyond the force limit too
      out.cart_velocity_reference_mps = 4.0;
    }
    return out;
  }
  void reset(const control::State& x) override { inner_->reset(x); }

 private:
  std::unique_ptr<control::ControllerScheme> inner_;
  int from_tick_;
  int ticks_ = 0;
};

struct Outcome {
  crane_sim::LockstepResult r;
  double peak_speed_mps = 0.0;
  std::optional<double> fault_s;
  std::string fault_reason;
};

Outcome run(drivers::cia402::Mode mode, double margin_mps) {
  crane_sim::LockstepOptions o;
  o.sim.disturbances.clear();
  o.sim.buttons = {{true, 1.0, 6.0}};
  o.duration_s = 8.0;
  o.can.drive.mode = mode;
  o.safety.overspeed_margin_mps = margin_mps;
  o.wrap_scheme = [](std::unique_ptr<control::ControllerScheme> s) {
    return std::make_unique<Runaway>(std::move(s), 3000);  // the scheme's 3000th tick: ~3 s
  };
  Outcome out;
  out.r = crane_sim::run_lockstep(o);
  for (const ctl::TraceRow& row : out.r.trace) {
    out.peak_speed_mps = std::max(out.peak_speed_mps, std::abs(row.cart_vel_mps));
  }
  for (const core::CoreEvent& e : out.r.events) {
    if (e.kind == core::EventKind::kFault && !out.fault_s) {
      out.fault_s = out.r.sim_time_at(e.time_ns);
      out.fault_reason = e.reason;
    }
  }
  std::printf("%s margin %.1f: peak speed %.3f m/s, fault at %s s, final %s (%s), clamped %llu\n",
              mode == drivers::cia402::Mode::kCyclicSynchronousTorque ? "cst" : "csv", margin_mps,
              out.peak_speed_mps, out.fault_s ? std::to_string(*out.fault_s).c_str() : "-",
              core::to_string(out.r.final_state), out.fault_reason.c_str(),
              static_cast<unsigned long long>(out.r.counters.clamped_setpoints));
  return out;
}

TEST(Overspeed, TorqueModeRunawayIsAFaultAndTheDriveQuickStops) {
  const Outcome free_run = run(drivers::cia402::Mode::kCyclicSynchronousTorque, 5.0);
  EXPECT_GT(free_run.peak_speed_mps, 2.0);  // what the guard is for
  const Outcome o = run(drivers::cia402::Mode::kCyclicSynchronousTorque, 0.1);
  ASSERT_TRUE(o.fault_s.has_value());
  EXPECT_EQ(o.r.final_state, SupervisorState::kFault);
  EXPECT_EQ(o.fault_reason,
            "cart over speed (velocity actual beyond the limit + safety.overspeed_margin_mps)");
  // 1.2 + 0.1 m/s, then 5 ms of hold and the quick stop's first ticks at about 14 m/s^2
  // ((1000 N - 150 N) / 59.4 kg): at most some 0.15 m/s beyond.
  EXPECT_LT(o.peak_speed_mps, 1.3 + 0.15);
  EXPECT_GT(o.r.counters.clamped_setpoints, 0u);  // 5000 N clipped to 1000 N
}

TEST(Overspeed, VelocityModeIsHeldAtTheLimitByTheClamp) {
  const Outcome o = run(drivers::cia402::Mode::kCyclicSynchronousVelocity, 0.1);
  EXPECT_GT(o.r.counters.clamped_setpoints, 0u);
  // The drive follows at most 1.2 m/s: no fault needed, no speed beyond limit + margin.
  EXPECT_LT(o.peak_speed_mps, 1.3);
}

}  // namespace
}  // namespace antisway
