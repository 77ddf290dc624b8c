// The degraded open-loop fallback: rate limiter -> ZV shaper -> PID velocity loop. Checked against
// the reference worked out by hand from the paper's crane, against a ramp without the shaper on
// the linear model and the nonlinear plant, and for bumpless take-over and no allocation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "common/rt/alloc_counter.hpp"
#include "control/controller_scheme.hpp"
#include "control/crane_model.hpp"
#include "control/fallback_scheme.hpp"
#include "control/pid.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::control {
namespace {

constexpr double kTs = 0.001;  // PID period of the paper's setup

SchemeConfig paper() {
  SchemeConfig c;
  c.kind = SchemeKind::kZvPid;
  c.pid.output_min = c.mpc.limits.force_min_n;
  c.pid.output_max = c.mpc.limits.force_max_n;
  return c;
}

// The ZV shaper for the paper's crane, from the formulas (l = 1.5 m, mp = 10 kg, Cp = 0.1):
// wn = sqrt(g/l), zeta = Cp / (2 mp l^2 wn), K = exp(-zeta pi / sqrt(1 - zeta^2)),
// A1 = 1/(1+K), A2 = K/(1+K), delay = pi / (wn sqrt(1 - zeta^2)) rounded to whole periods.
struct HandZv {
  double a1, a2;
  int delay_ticks;
};
HandZv hand_zv() {
  const double wn = std::sqrt(9.81 / 1.5);
  const double zeta = 0.1 / (2.0 * 10.0 * 1.5 * 1.5 * wn);
  const double root = std::sqrt(1.0 - zeta * zeta);
  const double k = std::exp(-zeta * std::numbers::pi / root);
  return {1.0 / (1.0 + k), k / (1.0 + k),
          static_cast<int>(std::lround(std::numbers::pi / (wn * root) / kTs))};
}

TEST(FallbackScheme, RejectsABadAcceleration) {
  for (double a : {0.0, -1.5, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    try {
      FallbackScheme s(paper(), FallbackConfig{a});
      ADD_FAILURE() << "accepted acceleration_mps2 = " << a;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("acceleration_mps2"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(FallbackScheme(paper(), FallbackConfig{}));
}

TEST(FallbackScheme, IsAShapedPidSchemeWithoutMpc) {
  FallbackScheme s(paper(), FallbackConfig{});
  EXPECT_EQ(s.kind(), SchemeKind::kZvPid);
  EXPECT_FALSE(s.uses_mpc());
  MpcPlan p;
  p.force_n = 12.0;
  p.substeps = 3;
  EXPECT_EQ(s.plan(State::Zero(), 1.0, p), SolveStatus::kNotSolved);
  EXPECT_EQ(p.force_n, 0.0);
  EXPECT_EQ(p.substeps, 0);
}

// A step of w = 1 m/s from rest. The limiter moves 1.5 m/s^2 * 1 ms = 1.5 mm/s per tick, so its
// output is min(1, 0.0015 (k+1)) at tick k and reaches 1 at tick 666 (667 * 0.0015 > 1). The
// shaper adds A1 times that now and A2 times it delay_ticks earlier: a ramp of slope A1 * 1.5 mm/s
// per tick up to A1, a plateau at A1 until tick D, a second ramp of slope A2 * 1.5 mm/s, then 1.
TEST(FallbackScheme, StepOfTheReferenceIsARampInTwoZvSteps) {
  const HandZv zv = hand_zv();
  FallbackScheme s(paper(), FallbackConfig{1.5});
  ASSERT_EQ(static_cast<int>(s.shaper().delay_samples()), zv.delay_ticks);
  ASSERT_GT(zv.delay_ticks, 667);  // the plateau exists (the ramp is shorter than half a period)
  s.reset(State::Zero());
  const int n = zv.delay_ticks + 1000;
  std::vector<double> v(n), lim(n);
  for (int k = 0; k < n; ++k) {
    v[k] = s.tick(State::Zero(), 1.0, MpcPlan{}, 0).cart_velocity_reference_mps;
    lim[k] = s.limited_reference_mps();
  }
  const double step = 0.0015;
  const int d = zv.delay_ticks;
  EXPECT_NEAR(v[0], zv.a1 * step, 1e-12);
  for (int k = 1; k <= 665; ++k) {
    ASSERT_NEAR(lim[k] - lim[k - 1], step, 1e-12) << k;
    ASSERT_NEAR(v[k] - v[k - 1], zv.a1 * step, 1e-12) << k;
  }
  EXPECT_NEAR(lim[665], 0.999, 1e-12);
  for (int k = 666; k < d; ++k) {
    ASSERT_EQ(lim[k], 1.0) << k;
    ASSERT_NEAR(v[k], zv.a1, 1e-12) << k;
  }
  EXPECT_NEAR(v[d], zv.a1 + zv.a2 * step, 1e-12);
  for (int k = d + 1; k <= d + 665; ++k) {
    ASSERT_NEAR(v[k] - v[k - 1], zv.a2 * step, 1e-12) << k;
  }
  for (int k = d + 666; k < n; ++k) ASSERT_NEAR(v[k], 1.0, 1e-12) << k;
  // Nearly equal halves: the rope damping of the paper's crane is tiny.
  EXPECT_NEAR(zv.a1, 0.5, 0.002);
}

TEST(FallbackScheme, RetunedForTheRopeFoundItShapesForThatRope) {
  // For a rope found 2.4 m instead of 1.5 m the shaper's second step comes half that rope's
  // period later (pi sqrt(l / g) / sqrt(1 - zeta^2), zeta of that rope), as if configured so.
  FallbackScheme s(paper(), FallbackConfig{1.5});
  ASSERT_TRUE(s.retune_rope(2.4));
  EXPECT_DOUBLE_EQ(s.rope_length_m(), 2.4);
  SchemeConfig configured = paper();
  configured.mpc.model.rope_length_m = 2.4;
  const FallbackScheme expected(configured, FallbackConfig{1.5});
  EXPECT_EQ(s.shaper().delay_samples(), expected.shaper().delay_samples());
  EXPECT_DOUBLE_EQ(s.shaper().first_amplitude(), expected.shaper().first_amplitude());
  const double wn = std::sqrt(9.81 / 2.4);
  const double zeta = 0.1 / (2.0 * 10.0 * 2.4 * 2.4 * wn);
  EXPECT_EQ(
      static_cast<int>(s.shaper().delay_samples()),
      static_cast<int>(std::lround(std::numbers::pi / (wn * std::sqrt(1.0 - zeta * zeta)) / kTs)));
  // Beyond 4x the configured rope there is no room (and nothing changes), nor for nonsense.
  EXPECT_FALSE(s.retune_rope(6.5));
  EXPECT_FALSE(s.retune_rope(0.0));
  EXPECT_FALSE(s.retune_rope(std::nan("")));
  EXPECT_DOUBLE_EQ(s.rope_length_m(), 2.4);
  EXPECT_EQ(s.shaper().delay_samples(), expected.shaper().delay_samples());
  EXPECT_TRUE(s.retune_rope(5.9));  // within 4 x 1.5 m
}

TEST(FallbackScheme, ReferenceIsClampedToTheVelocityLimitsAndNanMeansStop) {
  FallbackScheme s(paper(), FallbackConfig{1.5});
  s.reset(State::Zero());
  for (int k = 0; k < 5000; ++k) s.tick(State::Zero(), 10.0, MpcPlan{}, 0);
  EXPECT_DOUBLE_EQ(s.limited_reference_mps(), 1.2);  // Limits::cart_velocity_max_mps
  const double before = s.limited_reference_mps();
  s.tick(State::Zero(), std::numeric_limits<double>::quiet_NaN(), MpcPlan{}, 0);
  EXPECT_NEAR(s.limited_reference_mps(), before - 0.0015, 1e-12);  // ramping towards 0
}

// Another scheme drives the cart; the fallback takes over with that scheme's last reference and
// force. The first tick must reproduce the force (no jerk on the drive) and continue the reference.
TEST(FallbackScheme, EngageIsBumpless) {
  const SchemeConfig c = paper();
  auto plain = make_scheme([&] {
    SchemeConfig p = c;
    p.kind = SchemeKind::kPid;
    return p;
  }());
  const DiscreteModel m = discretize_zoh(continuous_model(c.mpc.model), kTs);
  for (double w_after : {0.0, 1.0, -1.0}) {
    State x = State::Zero();
    plain->reset(x);
    TickOutput last{};
    for (int k = 0; k < 300; ++k) {  // mid-acceleration: the PID is far from a steady state
      last = plain->tick(x, 1.0, MpcPlan{}, 0);
      x = m.Ad * x + m.Bd * last.force_n;
    }
    // Not a steady state: the force is far from the 20 N that holds 1 m/s against Cc, and the
    // sway is under way.
    ASSERT_GT(std::abs(last.force_n - 20.0), 10.0);
    ASSERT_GT(std::abs(x[kTheta]), 0.01);
    FallbackScheme fb(c, FallbackConfig{1.5});
    fb.engage(x, last.cart_velocity_reference_mps, last.force_n);
    const TickOutput first = fb.tick(x, w_after, MpcPlan{}, 0);
    EXPECT_NEAR(first.force_n, last.force_n, 1e-9 * std::abs(last.force_n)) << w_after;
    // One limiter step at most, weighted by A1.
    EXPECT_LE(std::abs(first.cart_velocity_reference_mps - last.cart_velocity_reference_mps),
              hand_zv().a1 * 0.0015 + 1e-12)
        << w_after;
  }
}

TEST(FallbackScheme, EngageWithoutAVelocityReferenceStartsFromTheMeasuredVelocity) {
  FallbackScheme fb(paper(), FallbackConfig{1.5});
  const State x(0.0, 0.8, 0.0, 0.0);
  fb.engage(x, std::numeric_limits<double>::quiet_NaN(), 250.0);  // plain MPC: no reference
  const TickOutput first = fb.tick(x, 0.8, MpcPlan{}, 0);
  EXPECT_NEAR(first.cart_velocity_reference_mps, 0.8, 1e-12);
  EXPECT_NEAR(first.force_n, 250.0, 1e-9);
  // A force beyond the drive's limit is taken as far as the saturation allows.
  fb.engage(x, 0.8, 5000.0);
  EXPECT_DOUBLE_EQ(fb.tick(x, 0.8, MpcPlan{}, 0).force_n, 1000.0);
}

struct StopRun {
  double residual_sway_rad = 0.0;  // max |theta| once the reference has settled
  double max_abs_force_n = 0.0;
  double stop_distance_m = 0.0;
  double final_velocity_mps = 0.0;
};

// From steady motion at 1 m/s (theta = 0 is the equilibrium of equation (1) at constant cart
// velocity; the force balancing the viscous friction is Cc * v = 20 N), the operator releases the
// button: w = 0 for 12 s. `controller(x)` returns the force; `plant(u)` advances one tick. The
// shaped reference ends after the ramp (0.667 s) plus the ZV delay (1.228 s); the residual is
// taken over 8..12 s, more than 1.5 sway periods (T = 2.457 s).
StopRun run_stop(const std::function<double(const State&)>& controller,
                 const std::function<State(double)>& plant, State x) {
  StopRun r;
  const double x0 = x[kCartPos];
  for (int k = 0; k < 12000; ++k) {
    const double u = controller(x);
    r.max_abs_force_n = std::max(r.max_abs_force_n, std::abs(u));
    x = plant(u);
    if (k >= 8000) r.residual_sway_rad = std::max(r.residual_sway_rad, std::abs(x[kTheta]));
  }
  r.stop_distance_m = x[kCartPos] - x0;
  r.final_velocity_mps = x[kCartVel];
  return r;
}

// The ramp without the shaper: the same limiter and the same PID, written out here.
std::function<double(const State&)> ramp_only(const SchemeConfig& c, double v0, double force0) {
  struct RampPid {
    Pid pid;
    double v;
  };
  auto state = std::make_shared<RampPid>(RampPid{Pid(c.pid), v0});
  state->pid.reset(v0, v0, force0);
  return [state](const State& x) {
    state->v = std::max(0.0, state->v - 0.0015);
    return state->pid.update(state->v, x[kCartVel]);
  };
}

std::function<double(const State&)> fallback(FallbackScheme& fb) {
  return [&fb](const State& x) { return fb.tick(x, 0.0, MpcPlan{}, 0).force_n; };
}

void expect_far_less_sway(const char* plant_name, const StopRun& shaped, const StopRun& ramp,
                          double force_limit_n) {
  const double deg = 180.0 / std::numbers::pi;
  std::printf(
      "fallback stop from 1 m/s on the %s: residual sway %.4f deg with ZV (ramp alone %.3f deg, "
      "ratio %.2f %%), peak force %.1f N (ramp alone %.1f N), stop distance %.3f m (ramp alone "
      "%.3f m)\n",
      plant_name, shaped.residual_sway_rad * deg, ramp.residual_sway_rad * deg,
      100.0 * shaped.residual_sway_rad / ramp.residual_sway_rad, shaped.max_abs_force_n,
      ramp.max_abs_force_n, shaped.stop_distance_m, ramp.stop_distance_m);
  // The ramp alone: a deceleration a = 1.5 m/s^2 held for tr = 2/3 s excites the pendulum to
  // (a/g) * 2 |sin(wn tr / 2)| = 0.153 * 1.506 = 0.230 rad (13.2 deg) when the cart follows
  // exactly; the finite stiffness of the loop changes that by a few percent.
  const double wn = std::sqrt(9.81 / 1.5);
  const double closed_form = 1.5 / 9.81 * 2.0 * std::abs(std::sin(wn * (2.0 / 3.0) / 2.0));
  EXPECT_NEAR(ramp.residual_sway_rad, closed_form, 0.1 * closed_form) << plant_name;
  EXPECT_LT(shaped.residual_sway_rad, 0.1 * ramp.residual_sway_rad) << plant_name;
  EXPECT_LT(shaped.max_abs_force_n, force_limit_n) << plant_name;  // never saturated
  EXPECT_NEAR(shaped.final_velocity_mps, 0.0, 1e-3) << plant_name;
  // The shaped reference keeps A2 of the speed for the ZV delay longer: A2 * 1.228 s more travel.
  EXPECT_NEAR(shaped.stop_distance_m - ramp.stop_distance_m, hand_zv().a2 * 1.228, 0.02)
      << plant_name;
}

TEST(FallbackScheme, StopLeavesFarLessSwayThanTheRampAloneOnTheLinearModel) {
  const SchemeConfig c = paper();
  const DiscreteModel m = discretize_zoh(continuous_model(c.mpc.model), kTs);
  const State start(0.0, 1.0, 0.0, 0.0);
  const double steady_force_n = c.mpc.model.cart_viscous_friction_ns_per_m * 1.0;
  auto linear_plant = [&m](State& x) {
    return [&m, &x](double u) {
      x = m.Ad * x + m.Bd * u;
      return x;
    };
  };

  FallbackScheme fb(c, FallbackConfig{1.5});
  fb.engage(start, 1.0, steady_force_n);
  State xs = start;
  const StopRun shaped = run_stop(fallback(fb), linear_plant(xs), start);
  State xr = start;
  const StopRun ramp = run_stop(ramp_only(c, 1.0, steady_force_n), linear_plant(xr), start);
  expect_far_less_sway("linear model", shaped, ramp, c.mpc.limits.force_max_n);
}

TEST(FallbackScheme, StopLeavesFarLessSwayThanTheRampAloneOnTheNonlinearPlant) {
  const SchemeConfig c = paper();
  sim::PlantParams p;
  p.crane = c.mpc.model;
  p.crane.cart_viscous_friction_ns_per_m = 0.0;  // no friction; the loop does not know
  auto nonlinear_plant = [](sim::NonlinearCrane& plant) {
    return [&plant](double u) {
      plant.step(u, 0.0, kTs);
      const sim::PlantState& s = plant.state();
      return State(s.cart_pos_m, s.cart_vel_mps, s.theta_rad, s.theta_dot_rad_s);
    };
  };
  const State start(0.0, 1.0, 0.0, 0.0);
  sim::PlantState moving;
  moving.cart_vel_mps = 1.0;
  moving.stuck = false;

  sim::NonlinearCrane plant_s(p);
  plant_s.reset(moving);
  FallbackScheme fb(c, FallbackConfig{1.5});
  fb.engage(start, 1.0, 0.0);
  const StopRun shaped = run_stop(fallback(fb), nonlinear_plant(plant_s), start);

  sim::NonlinearCrane plant_r(p);
  plant_r.reset(moving);
  const StopRun ramp = run_stop(ramp_only(c, 1.0, 0.0), nonlinear_plant(plant_r), start);
  expect_far_less_sway("nonlinear plant", shaped, ramp, c.mpc.limits.force_max_n);
}

TEST(FallbackScheme, TickDoesNotAllocate) {
  namespace ac = rt::alloc_counter;
  ASSERT_NE(ac::coverage(), ac::Coverage::kNone) << "the allocation hooks are linked in";
  const SchemeConfig c = paper();
  const DiscreteModel m = discretize_zoh(continuous_model(c.mpc.model), kTs);
  FallbackScheme fb(c, FallbackConfig{1.5});
  State x = State::Zero();
  MpcPlan plan;
  double sink = 0.0;
  const ac::Scope scope;
  fb.reset(x);
  for (int k = 0; k < 6000; ++k) {
    const double w = k < 3000 ? 1.0 : -0.5;
    if (k == 4000) fb.engage(x, 0.3, 50.0);
    const TickOutput o = fb.tick(x, w, plan, k % 24);
    fb.plan(x, w, plan);
    x = m.Ad * x + m.Bd * o.force_n;
    sink += o.force_n;
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace antisway::control
