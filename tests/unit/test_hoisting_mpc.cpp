// The MPC with a changing rope (control/hoisting_model, control/hoisting_mpc): the model against
// the hoisting crane's equations of motion, its discretisation against a fine-step integration,
// the rebuilt QP against today's condenser from scratch, today's plans bit for bit with the
// configured rope, the prediction against the hoisting plant over a lift, and the closed loop
// over the length range with the rope moving.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "control/hoisting_model.hpp"
#include "control/hoisting_mpc.hpp"
#include "control/mpc.hpp"
#include "control/mpc_condenser.hpp"
#include "control/pendulum_mode.hpp"
#include "tools/sim/hoisting_crane.hpp"

namespace antisway::control {
namespace {

// The cart and sway rows of the hoisting crane's Lagrange equations (tools/sim/hoisting_crane.hpp)
// with the rope's length, rate and acceleration prescribed, solved for (x'', th'').
Eigen::Vector4d nonlinear_derivative(const CraneParams& p, const RopeMotion& r,
                                     const Eigen::Vector4d& s, double u) {
  const double mc = p.cart_mass_kg, mp = p.payload_mass_kg, g = p.gravity_mps2;
  const double l = r.length_m, ld = r.rate_mps, ldd = r.accel_mps2;
  const double v = s[1], th = s[2], w = s[3];
  Eigen::Matrix2d m;
  m << mc + mp, mp * l * std::cos(th), mp * l * std::cos(th), mp * l * l;
  const Eigen::Vector2d f(
      u - p.cart_viscous_friction_ns_per_m * v + mp * l * w * w * std::sin(th) -
          2.0 * mp * ld * w * std::cos(th) - mp * std::sin(th) * ldd,
      -p.rope_damping_nms_per_rad * w - mp * g * l * std::sin(th) - 2.0 * mp * l * ld * w);
  const Eigen::Vector2d acc = m.partialPivLu().solve(f);
  return Eigen::Vector4d(v, acc[0], w, acc[1]);
}

TEST(HoistingModel, IsTheJacobianOfTheHoistingCranesEquations) {
  const CraneParams p;
  for (const RopeMotion r : {RopeMotion{0.5, 0.5, 0.0}, RopeMotion{2.0, -0.4, 0.3},
                             RopeMotion{10.0, 0.5, -0.5}, RopeMotion{1.5, 0.0, 0.0}}) {
    const LinearModel m = hoisting_model(p, r);
    constexpr double h = 1e-6;
    Eigen::Matrix4d a;
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector4d e = Eigen::Vector4d::Unit(j) * h;
      a.col(j) =
          (nonlinear_derivative(p, r, e, 0.0) - nonlinear_derivative(p, r, -e, 0.0)) / (2 * h);
    }
    const Eigen::Vector4d b = (nonlinear_derivative(p, r, Eigen::Vector4d::Zero(), 1.0) -
                               nonlinear_derivative(p, r, Eigen::Vector4d::Zero(), -1.0)) /
                              2.0;
    EXPECT_LT((m.A - a).cwiseAbs().maxCoeff(), 1e-6 * a.cwiseAbs().maxCoeff()) << r.length_m;
    EXPECT_LT((m.B - b).cwiseAbs().maxCoeff(), 1e-9 * b.cwiseAbs().maxCoeff()) << r.length_m;
    // Payload horizontal velocity x' + l' sin th + l th' cos th, linearised.
    EXPECT_EQ(m.C, Eigen::RowVector4d(0.0, 1.0, r.rate_mps, r.length_m));
  }
}

TEST(HoistingModel, WithTheRopeAtRestIsTodaysModelBitForBit) {
  for (const double l : {0.5, 1.5, 3.7, 10.0}) {
    CraneParams p;
    p.rope_length_m = l;
    const LinearModel today = continuous_model(p);
    const LinearModel held = hoisting_model(CraneParams{}, RopeMotion{l, 0.0, 0.0});
    EXPECT_EQ(std::memcmp(today.A.data(), held.A.data(), sizeof(double) * 16), 0) << l;
    EXPECT_EQ(std::memcmp(today.B.data(), held.B.data(), sizeof(double) * 4), 0) << l;
    EXPECT_EQ(std::memcmp(today.C.data(), held.C.data(), sizeof(double) * 4), 0) << l;
  }
}

TEST(HoistingModel, ItsZeroOrderHoldMatchesAFineStepIntegration) {
  // RK4 at T/2000 of x' = A x + B u from each unit state and from rest under a unit force.
  const CraneParams p;
  for (const RopeMotion r : {RopeMotion{0.5, -0.5, 0.0}, RopeMotion{10.0, 0.5, 0.0}}) {
    const LinearModel m = hoisting_model(p, r);
    const double period = 0.024;
    const DiscreteModel d = discretize_zoh(m, period);
    auto integrate = [&](Eigen::Vector4d s, double u) {
      const int n = 2000;
      const double h = period / n;
      auto f = [&](const Eigen::Vector4d& y) -> Eigen::Vector4d { return m.A * y + m.B * u; };
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector4d k1 = f(s), k2 = f(s + 0.5 * h * k1), k3 = f(s + 0.5 * h * k2),
                              k4 = f(s + h * k3);
        s += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      return s;
    };
    for (int j = 0; j < 4; ++j) {
      EXPECT_LT((d.Ad.col(j) - integrate(Eigen::Vector4d::Unit(j), 0.0)).cwiseAbs().maxCoeff(),
                1e-13);
    }
    const Eigen::Vector4d bd = integrate(Eigen::Vector4d::Zero(), 1.0);
    EXPECT_LT((d.Bd - bd).cwiseAbs().maxCoeff(), 1e-13 * (1.0 + bd.cwiseAbs().maxCoeff()));
  }
}

MpcConfig long_horizon_config() {
  MpcConfig c;
  c.prediction_horizon = 263;  // one period of a 10 m rope at 24 ms
  return c;
}

MpcConfig soft_terminal_config() {
  MpcConfig c;
  c.prediction_horizon = 60;
  c.control_horizon = 8;
  c.limits.sway_max_deg = 3.0;
  c.weight_sway_angle = 2e-3;
  c.terminal_step = 40;
  c.terminal_weight = 0.5;
  c.force_reference_ns_per_m = 20.0;
  return c;
}

// The antisway scheme's plans on a hoisted 10 m rope (tuning: auto): N_C = 32 moves, the stopping
// plan's soft rows, sway-angle weight and terminal penalty.
MpcConfig antisway_long_rope_config() {
  MpcConfig c = soft_terminal_config();
  c.prediction_horizon = 265;
  c.control_horizon = 32;
  c.terminal_step = 200;
  return c;
}

// Today's condenser, from scratch, on the model at rope r (l and wn at r's length).
MpcCondenser from_scratch(const MpcConfig& c, const RopeMotion& r) {
  CraneParams at = c.model;
  at.rope_length_m = r.length_m;
  OcpSettings o{c.prediction_horizon, c.control_horizon, c.weight_sway_rate, c.weight_force,
                c.weight_sway_angle};
  o.rope_length_m = r.length_m;
  o.natural_frequency_rad_s = pendulum_mode(at).natural_frequency_rad_s;
  o.force_reference_ns_per_m = c.force_reference_ns_per_m;
  o.terminal_step = c.terminal_step;
  o.terminal_weight = c.terminal_weight;
  return MpcCondenser(discretize_zoh(hoisting_model(c.model, r), c.period_s), o, c.limits);
}

double rel_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::ArrayXXd fa = a.array(), fb = b.array();
  // Infinite bounds must agree exactly; finite entries to rounding.
  double worst = 0.0;
  const double scale = std::max(1.0, fb.isFinite().select(fb.abs(), 0.0).maxCoeff());
  for (Eigen::Index i = 0; i < fa.size(); ++i) {
    const double x = fa.data()[i], y = fb.data()[i];
    if (!std::isfinite(y)) {
      if (x != y) return INFINITY;
      continue;
    }
    worst = std::max(worst, std::abs(x - y) / scale);
  }
  return worst;
}

TEST(HoistingMpc, TheRebuiltQpIsTodaysCondensationFromScratchAtTheSameRope) {
  for (const MpcConfig& c :
       {long_horizon_config(), soft_terminal_config(), antisway_long_rope_config()}) {
    HoistingMpc mpc(c);
    MpcPlan plan;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const RopeMotion r : {RopeMotion{4.0, 0.0, 0.0}, RopeMotion{0.5, -0.5, 0.0},
                               RopeMotion{10.0, 0.5, 0.2}, RopeMotion{2.3, 0.37, -0.1}}) {
      mpc.step(State::Zero(), 0.0, r, plan);
      ASSERT_EQ(mpc.built_for().length_m, r.length_m);
      const MpcCondenser ref = from_scratch(c, r);
      EXPECT_LT(rel_diff(mpc.structure().H, ref.structure().H), 1e-13) << r.length_m;
      EXPECT_LT(rel_diff(mpc.structure().G, ref.structure().G), 1e-13) << r.length_m;
      EXPECT_EQ(mpc.structure().lb, ref.structure().lb);
      EXPECT_EQ(mpc.structure().ub, ref.structure().ub);
      const int n = ref.num_variables(), m = ref.num_general_constraints();
      Eigen::VectorXd g(n), lba(m), uba(m), g0(n), lba0(m), uba0(m);
      for (int k = 0; k < 20; ++k) {
        const State x(3 * u(rng), u(rng), 0.2 * u(rng), 0.5 * u(rng));
        const double w = u(rng);
        mpc.update(x, w, g, lba, uba);
        ref.update(x, w, g0, lba0, uba0);
        EXPECT_LT(rel_diff(g, g0), 1e-12);
        EXPECT_LT(rel_diff(lba, lba0), 1e-12);
        EXPECT_LT(rel_diff(uba, uba0), 1e-12);
      }
    }
  }
}

// SwayWeights::kScaledWithRope: at rope l the QP is today's condensation with lambda_1 (l/l0)^2
// and lambda_theta (l/l0), l0 the configured rope.
TEST(HoistingMpc, ScaledSwayWeightsAreTheConfiguredRopesScaledAsThePayloadMotion) {
  const MpcConfig c = antisway_long_rope_config();
  HoistingMpc mpc(c, SwayWeights::kScaledWithRope);
  MpcPlan plan;
  for (const RopeMotion r : {RopeMotion{4.0, 0.0, 0.0}, RopeMotion{9.0, 0.4, 0.0}}) {
    mpc.step(State::Zero(), 0.0, r, plan);
    MpcConfig scaled = c;
    const double share = r.length_m / c.model.rope_length_m;
    scaled.weight_sway_rate = c.weight_sway_rate * share * share;
    scaled.weight_sway_angle = c.weight_sway_angle * share;
    const MpcCondenser ref = from_scratch(scaled, r);
    EXPECT_LT(rel_diff(mpc.structure().H, ref.structure().H), 1e-13) << r.length_m;
    const MpcCondenser unscaled = from_scratch(c, r);
    // The sway weights are small beside the payload-speed term: far above rounding all the same.
    EXPECT_GT(rel_diff(mpc.structure().H, unscaled.structure().H), 1e-6) << r.length_m;
    Eigen::VectorXd g(ref.num_variables()), lba(ref.num_general_constraints()), uba(lba.size());
    Eigen::VectorXd g0(g.size()), lba0(lba.size()), uba0(lba.size());
    const State x(0.3, 0.5, 0.05, -0.1);
    mpc.update(x, 0.7, g, lba, uba);
    ref.update(x, 0.7, g0, lba0, uba0);
    EXPECT_LT(rel_diff(g, g0), 1e-12) << r.length_m;
  }
}

// A plan handed the previous period's solution of another plan continues from it exactly as that
// plan would have (same configuration, same rope, same state): the warm start is all it carries.
TEST(HoistingMpc, AnAdoptedWarmStartContinuesLikeThePlanItCameFrom) {
  const MpcConfig c = soft_terminal_config();
  HoistingMpc a(c), b(c);
  const RopeMotion rope{3.0, -0.3, 0.0};
  const DiscreteModel m = discretize_zoh(hoisting_model(c.model, rope), c.period_s);
  State x = State::Zero();
  MpcPlan pa, pb;
  for (int k = 0; k < 60; ++k) {
    a.step(x, 1.5, rope, pa);
    x = m.Ad * x + m.Bd * pa.force_n;
  }
  b.step(State(0.0, -0.4, 0.02, 0.0), -1.0, RopeMotion{1.0, 0.0, 0.0}, pb);  // another history
  b.adopt_warm_start(a);
  for (int k = 0; k < 5; ++k) {
    a.step(x, 0.0, rope, pa);
    b.step(x, 0.0, rope, pb);
    ASSERT_EQ(std::memcmp(&pa, &pb, sizeof(MpcPlan)), 0) << "step " << k;
    x = m.Ad * x + m.Bd * pa.force_n;
  }
  MpcConfig other = c;
  other.prediction_horizon = 61;
  HoistingMpc wrong(other);
  EXPECT_THROW(wrong.adopt_warm_start(a), std::invalid_argument);
}

TEST(HoistingMpc, WithTheConfiguredRopeHeldItsPlansAreTodaysBitForBit) {
  for (const MpcConfig& c : {MpcConfig{}, long_horizon_config(), soft_terminal_config()}) {
    Mpc today(c);
    HoistingMpc hoisting(c);
    const DiscreteModel m = discretize_zoh(continuous_model(c.model), c.period_s);
    const RopeMotion held{c.model.rope_length_m, 0.0, 0.0};
    State x = State::Zero();
    int constrained = 0;
    for (int k = 0; k < 500; ++k) {
      const double t = k * c.period_s;
      // Beyond the 1.2 m/s limit both ways, so that velocity rows become active.
      const double w = (t >= 0.5 && t < 4.0) ? 2.0 : (t >= 5.0 && t < 8.0 ? -2.0 : 0.0);
      MpcPlan a, b;
      today.step(x, w, a);
      hoisting.step(x, w, held, b);
      ASSERT_EQ(std::memcmp(&a, &b, sizeof(MpcPlan)), 0) << "step " << k;
      constrained += a.iterations > 0;
      x = m.Ad * x + m.Bd * (a.force_n + (t > 9.0 ? 300.0 : 0.0));
    }
    EXPECT_GT(constrained, 10);
  }
}

TEST(HoistingMpc, RejectsABadRopeAndKeepsItsQp) {
  HoistingMpc mpc(MpcConfig{});
  MpcPlan plan;
  ASSERT_EQ(mpc.step(State::Zero(), 0.0, RopeMotion{2.0, 0.1, 0.0}, plan), SolveStatus::kOptimal);
  for (const RopeMotion r :
       {RopeMotion{0.0, 0.0, 0.0}, RopeMotion{-1.0, 0.0, 0.0}, RopeMotion{NAN, 0.0, 0.0},
        RopeMotion{2.0, INFINITY, 0.0}, RopeMotion{2.0, 0.0, NAN}, RopeMotion{1e3, 0.0, 0.0}}) {
    plan.force_n = 5.0;
    EXPECT_EQ(mpc.step(State(0, 0.5, 0, 0), 0.0, r, plan), SolveStatus::kNonFiniteInput);
    EXPECT_EQ(plan.force_n, 0.0);
    EXPECT_EQ(mpc.built_for().length_m, 2.0);
  }
  EXPECT_THROW(
      {
        MpcConfig c;
        c.solver = QpSolverKind::kIpopt;
        HoistingMpc bad(c);
      },
      std::invalid_argument);
}

// The hoisting plant lifting (or lowering) at a constant rope rate: brake open, hoist force the
// holding force of the moment, so that l'' = 0 up to the plant's sub-step.
struct Lift {
  sim::HoistingCrane crane;
  explicit Lift(const sim::HoistingPlantParams& p, double l0, double rate, double theta0)
      : crane(p) {
    sim::HoistingState s;
    s.rope_length_m = l0;
    s.theta_rad = theta0;
    s.brake_closed = false;
    s.rope_speed_mps = rate;
    crane.reset(s);
  }
  void advance(double force_n, double dt) {
    for (int j = 0; j < 24; ++j) crane.step(force_n, 0.0, crane.holding_force_n(force_n), dt / 24);
  }
  State state() const {
    const auto& s = crane.state();
    return State(s.cart_pos_m, s.cart_vel_mps, s.theta_rad, s.theta_dot_rad_s);
  }
};

TEST(HoistingMpc, ItsPredictionFollowsTheHoistingPlantOverALift) {
  // A 4 s lift from 3 m at 0.4 m/s with a 0.01 rad swing and the cart pushed to and fro. Each
  // period the model is rebuilt at the plant's length and rate and predicts the next state: the
  // chain of those one-period predictions, and the frozen model's prediction one second ahead.
  sim::HoistingPlantParams p;
  const double period = 0.024;
  Lift lift(p, 3.0, -0.4, 0.005);
  State chained = lift.state();
  double max_theta = 0.0, chain_err = 0.0, step_err = 0.0, ahead_err = 0.0, today_ahead_err = 0.0;
  std::vector<State> plant_states;
  std::vector<RopeMotion> ropes;
  std::vector<double> forces;
  const int steps = static_cast<int>(4.0 / period);
  for (int k = 0; k < steps; ++k) {
    const double t = k * period;
    const double u = t < 1.0 ? 3.0 : (t < 2.0 ? -3.0 : 0.0);
    const auto& hs = lift.crane.state();
    const RopeMotion r{hs.rope_length_m, hs.rope_speed_mps, 0.0};
    const DiscreteModel d = discretize_zoh(hoisting_model(p.crane, r), period);
    const State x = lift.state();
    plant_states.push_back(x);
    ropes.push_back(r);
    forces.push_back(u);
    const State one = d.Ad * x + d.Bd * u;
    chained = d.Ad * chained + d.Bd * u;
    lift.advance(u, period);
    const State y = lift.state();
    max_theta = std::max(max_theta, std::abs(y[kTheta]));
    step_err = std::max(step_err, std::abs(one[kTheta] - y[kTheta]));
    chain_err = std::max(chain_err, std::abs(chained[kTheta] - y[kTheta]));
  }
  plant_states.push_back(lift.state());
  // One second ahead from each state with the model frozen at that state's rope (what one QP
  // predicts), and with today's model (no rope rate) at that length.
  const int ahead = static_cast<int>(std::round(1.0 / period));
  for (int k = 0; k + ahead < steps; k += 5) {
    const DiscreteModel d = discretize_zoh(hoisting_model(p.crane, ropes[k]), period);
    CraneParams at = p.crane;
    at.rope_length_m = ropes[k].length_m;
    const DiscreteModel d0 = discretize_zoh(continuous_model(at), period);
    State a = plant_states[k], b = a;
    for (int j = 0; j < ahead; ++j) {
      a = d.Ad * a + d.Bd * forces[k + j];
      b = d0.Ad * b + d0.Bd * forces[k + j];
    }
    ahead_err = std::max(ahead_err, std::abs(a[kTheta] - plant_states[k + ahead][kTheta]));
    today_ahead_err =
        std::max(today_ahead_err, std::abs(b[kTheta] - plant_states[k + ahead][kTheta]));
  }
  ASSERT_LT(lift.crane.state().rope_length_m, 1.5);
  ASSERT_GT(max_theta, 0.005);
  ASSERT_LT(max_theta, 0.03);
  RecordProperty("step_err", std::to_string(step_err / max_theta));
  RecordProperty("chain_err", std::to_string(chain_err / max_theta));
  RecordProperty("ahead_err", std::to_string(ahead_err / max_theta));
  RecordProperty("today_ahead_err", std::to_string(today_ahead_err / max_theta));
  std::printf("max theta %.4g rad; one period %.3g, chained %.3g, 1 s frozen %.3g, today %.3g\n",
              max_theta, step_err / max_theta, chain_err / max_theta, ahead_err / max_theta,
              today_ahead_err / max_theta);
  // Measured: one period 4.4e-6 of the largest angle, the chain over the lift 7.2e-3; one second
  // ahead with (l, l') frozen 0.155, with today's model at the same length 0.221: freezing the
  // rope over a long horizon is the prediction's main error.
  EXPECT_LT(step_err, 2e-5 * max_theta);
  EXPECT_LT(chain_err, 1.5e-2 * max_theta);
  EXPECT_LT(ahead_err, 0.2 * max_theta);
  EXPECT_LT(ahead_err, 0.8 * today_ahead_err);
}

// The linear time-varying plant (hoisting_model along l(t)) with the rope running to and fro at
// +-rate between lo and hi, and the MPC's force on the cart.
struct RegulationResult {
  double initial_energy, final_energy, final_cart_speed;
  bool all_optimal;
};

RegulationResult regulate(const MpcConfig& c, double lo, double hi, double rate, double seconds) {
  HoistingMpc mpc(c);
  const double dt = 1e-3;
  const int substeps = static_cast<int>(std::round(c.period_s / dt));
  double l = rate > 0 ? lo : hi;
  double r = rate;
  State x(0.0, 0.0, 0.1, 0.0);
  auto energy = [&](const State& s) {
    return 0.5 *
           (l * l * s[kThetaDot] * s[kThetaDot] + c.model.gravity_mps2 * l * s[kTheta] * s[kTheta]);
  };
  RegulationResult out{energy(x), 0.0, 0.0, true};
  for (int k = 0; k * c.period_s < seconds; ++k) {
    MpcPlan plan;
    out.all_optimal &= mpc.step(x, 0.0, RopeMotion{l, r, 0.0}, plan) == SolveStatus::kOptimal;
    for (int j = 0; j < substeps; ++j) {
      const DiscreteModel d = discretize_zoh(hoisting_model(c.model, RopeMotion{l, r, 0.0}), dt);
      x = d.Ad * x + d.Bd * plan.force_n;
      l += r * dt;
      if (l >= hi) {
        l = hi;
        r = -std::abs(r);
      }
      if (l <= lo) {
        l = lo;
        r = std::abs(r);
      }
    }
  }
  out.final_energy = energy(x);
  out.final_cart_speed = std::abs(x[kCartVel]);
  return out;
}

TEST(HoistingMpc, RegulatesASwingToRestAcrossTheLengthRangeWithTheRopeMoving) {
  // A 0.1 rad swing, the reference 0, the rope running at 0.5 m/s between 0.8 l and 1.2 l (inside
  // 0.5-10 m); one period of the 10 m rope in the horizon. After 30 s the swing's energy
  // (per unit mass) is below 1e-4 of the initial and the cart has stopped.
  const MpcConfig c = long_horizon_config();
  for (const double l0 : {0.5, 1.0, 2.0, 4.0, 10.0}) {
    for (const double rate : {0.5, -0.5}) {
      const double lo = std::max(0.5, 0.8 * l0), hi = std::min(10.0, 1.2 * l0);
      const RegulationResult res = regulate(c, lo, hi, rate, 30.0);
      std::printf("l %.1f rate %+.1f: energy %.3g -> %.3g, cart %.3g m/s\n", l0, rate,
                  res.initial_energy, res.final_energy, res.final_cart_speed);
      EXPECT_TRUE(res.all_optimal) << l0 << " " << rate;
      EXPECT_LT(res.final_energy, 1e-4 * res.initial_energy) << l0 << " " << rate;
      EXPECT_LT(res.final_cart_speed, 1e-2) << l0 << " " << rate;
    }
  }
}

}  // namespace
}  // namespace antisway::control
