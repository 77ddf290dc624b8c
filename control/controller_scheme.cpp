#include "control/controller_scheme.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "control/antisway_scheme.hpp"
#include "control/pendulum_mode.hpp"
#include "control/rope_shaper.hpp"
#include "control/zv_shaper.hpp"

namespace antisway::control {

namespace {

constexpr double kNoReference = std::numeric_limits<double>::quiet_NaN();

double clamp_force(double f, const Limits& l) {
  return std::clamp(f, l.force_min_n, l.force_max_n);
}

class MpcScheme final : public ControllerScheme {
 public:
  explicit MpcScheme(const SchemeConfig& c) : mpc_(c.mpc) {}
  SchemeKind kind() const override { return SchemeKind::kMpc; }
  bool uses_mpc() const override { return true; }
  SolveStatus plan(const State& x, double w, MpcPlan& out) override { return mpc_.step(x, w, out); }
  TickOutput tick(const State&, double, const MpcPlan& plan, int) override {
    const double f = clamp_force(plan.force_n, mpc_.config().limits);
    return {f, f, kNoReference};
  }
  void reset(const State&) override { mpc_.reset(); }
  void reset_loop(const State&) override {}  // the RT side holds no state of its own

 private:
  Mpc mpc_;
};

class MpcPidScheme final : public ControllerScheme {
 public:
  explicit MpcPidScheme(const SchemeConfig& c) : config_(c), mpc_(c.mpc), pid_(c.pid) {}
  SchemeKind kind() const override { return SchemeKind::kMpcPid; }
  bool uses_mpc() const override { return true; }
  SolveStatus plan(const State& x, double w, MpcPlan& out) override { return mpc_.step(x, w, out); }
  TickOutput tick(const State& x, double, const MpcPlan& plan, int substep) override {
    double v_ref = plan.cart_velocity_next_mps;
    if (config_.velocity_reference == VelocityReference::kPerSubstep && plan.substeps > 0) {
      v_ref = plan.substep_cart_velocity_mps[std::clamp(substep, 0, plan.substeps - 1)];
    }
    const double ff = plan.force_n + friction_feedforward(config_, v_ref);
    const double f = pid_.update(v_ref, x[kCartVel], ff);
    return {f, ff, v_ref};
  }
  void reset(const State& x) override {
    mpc_.reset();
    pid_.reset(x[kCartVel], x[kCartVel]);
  }
  void reset_loop(const State& x) override { pid_.reset(x[kCartVel], x[kCartVel]); }

 private:
  SchemeConfig config_;
  Mpc mpc_;
  Pid pid_;
};

class PidScheme final : public ControllerScheme {
 public:
  explicit PidScheme(const SchemeConfig& c, bool shaped)
      : config_(c),
        pid_(c.pid),
        shaped_(shaped),
        shaper_(make_rope_shaper(c.mpc.model, c.pid.period_s, c.longest_rope_m)) {}
  SchemeKind kind() const override { return shaped_ ? SchemeKind::kZvPid : SchemeKind::kPid; }
  bool uses_mpc() const override { return false; }
  SolveStatus plan(const State&, double, MpcPlan& out) override {
    out = MpcPlan{};
    return SolveStatus::kNotSolved;
  }
  TickOutput tick(const State& x, double w, const MpcPlan&, int) override {
    const double v_ref = shaped_ ? shaper_.update(w) : w;
    const double ff = friction_feedforward(config_, v_ref);
    return {pid_.update(v_ref, x[kCartVel], ff), ff, v_ref};
  }
  // The shaper follows the hoisted rope (its delay and amplitudes of the moment, no restart).
  void observe_rope_length_for_tick(double length_m) override {
    if (shaped_) follow_rope(shaper_, config_.mpc.model, length_m);
  }
  void reset(const State& x) override {
    shaper_.reset(0.0);
    pid_.reset(0.0, x[kCartVel]);
  }

 private:
  SchemeConfig config_;
  Pid pid_;
  bool shaped_;
  ZvShaper shaper_;
};

}  // namespace

double friction_feedforward(const SchemeConfig& c, double v_ref) {
  if (c.friction_feedforward_n <= 0.0) return 0.0;
  const double band = std::max(c.friction_feedforward_band_mps, 1e-6);
  return c.friction_feedforward_n * std::clamp(v_ref / band, -1.0, 1.0);
}

std::unique_ptr<ControllerScheme> make_scheme(const SchemeConfig& c) {
  if (c.kind == SchemeKind::kMpc || c.kind == SchemeKind::kMpcPid ||
      c.kind == SchemeKind::kAntisway) {
    const double ratio = c.mpc.period_s / c.pid.period_s;
    if (std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0) {
      throw std::invalid_argument("the MPC period must be a whole multiple of the PID period");
    }
  }
  switch (c.kind) {
    case SchemeKind::kMpc:
      return std::make_unique<MpcScheme>(c);
    case SchemeKind::kMpcPid:
      return std::make_unique<MpcPidScheme>(c);
    case SchemeKind::kZvPid:
      return std::make_unique<PidScheme>(c, true);
    case SchemeKind::kPid:
      return std::make_unique<PidScheme>(c, false);
    case SchemeKind::kAntisway:
      return make_antisway_scheme(c);
  }
  throw std::invalid_argument("unknown controller scheme");
}

}  // namespace antisway::control
