#include "control/hoisting_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "control/active_set_qp_solver.hpp"
#include "control/mpc_condenser.hpp"
#include "control/pendulum_mode.hpp"

namespace antisway::control {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("hoisting MPC config: " + what);
}

// Mpc's own checks (mpc.cpp), plus the solver: the rebuild must not allocate.
const MpcConfig& validated(const MpcConfig& c) {
  require(c.solver == QpSolverKind::kActiveSet, "solver must be the active-set solver");
  require(std::isfinite(c.period_s) && c.period_s > 0.0, "period_s must be positive and finite");
  require(std::isfinite(c.substep_period_s) && c.substep_period_s > 0.0,
          "substep_period_s must be positive and finite");
  const double ratio = c.period_s / c.substep_period_s;
  const double substeps = std::round(ratio);
  require(substeps >= 1.0 && std::abs(ratio - substeps) <= 1e-9 * ratio,
          "period_s must be a whole multiple of substep_period_s");
  require(substeps <= kMaxPlanSubsteps,
          "period_s / substep_period_s must not exceed " + std::to_string(kMaxPlanSubsteps));
  require(c.control_horizon <= kMaxControlHorizon,
          "control_horizon must not exceed " + std::to_string(kMaxControlHorizon));
  require(c.max_iterations >= 1, "max_iterations must be >= 1");
  return c;
}

// As Mpc's (mpc.cpp): the construction-time QP must be today's, bit for bit.
OcpSettings ocp_settings(const MpcConfig& c) {
  OcpSettings o{c.prediction_horizon, c.control_horizon, c.weight_sway_rate, c.weight_force,
                c.weight_sway_angle};
  o.rope_length_m = c.model.rope_length_m;
  o.natural_frequency_rad_s = pendulum_mode(c.model).natural_frequency_rad_s;
  o.force_reference_ns_per_m = c.force_reference_ns_per_m;
  if (c.terminal_weight > 0.0) {
    o.terminal_step = c.terminal_step;
    o.terminal_weight = c.terminal_weight;
  }
  return o;
}

bool same_rope(const RopeMotion& a, const RopeMotion& b) {
  return a.length_m == b.length_m && a.rate_mps == b.rate_mps && a.accel_mps2 == b.accel_mps2;
}

RopeMotion configured_rope(const MpcConfig& c) {
  return RopeMotion{c.model.rope_length_m, 0.0, 0.0};
}

int solver_cap(const MpcConfig& c, const MpcCondenser& condenser) {
  // As Mpc: the soft rows need a cap that covers the variables and rows once.
  return condenser.soft() ? std::max(c.max_iterations, condenser.num_variables() +
                                                           condenser.num_general_constraints())
                          : c.max_iterations;
}

}  // namespace

struct HoistingMpc::Impl {
  Impl(const MpcConfig& c, SwayWeights w)
      : config(validated(c)),
        weights(w),
        ocp(ocp_settings(c)),
        substeps(static_cast<int>(std::round(c.period_s / c.substep_period_s))),
        built(configured_rope(c)),
        model(discretize_zoh(hoisting_model(c.model, built), c.period_s)),
        substep_model(discretize_zoh(hoisting_model(c.model, built), c.substep_period_s)),
        initial(model, ocp, c.limits),
        qp(initial.structure()),
        solver(qp, solver_cap(c, initial)) {
    np = ocp.prediction_horizon;
    nc = ocp.control_horizon;
    nz = initial.num_variables();
    const int m = initial.num_general_constraints();
    soft = initial.soft();
    impulse.resize(np);
    step.resize(np);
    powers.setZero(4, 4 * nc);
    py.setZero(np, 4);
    pt.setZero(np, 4);
    pv.setZero(np, 4);
    pa.setZero(np, 4);
    st_term.setZero(3, nc);
    hn.setZero(nc, nc);
    fx.setZero(nz, 4);
    fw.setZero(nz);
    g_const.setZero(nz);
    g.setZero(nz);
    lbA.setZero(m);
    ubA.setZero(m);
    z.setZero(nz);
    fallback.setZero(nz);
    sway_max_rad = c.limits.sway_max_deg * std::numbers::pi / 180.0;
  }

  // The condensing of MpcCondenser's constructor at `rope`, into the buffers sized above, using
  // the structure of the prediction: with move blocking, move j < N_C - 1 acts at step j only, so
  // its column of the prediction is the impulse response e_m = Ad^(m-1) Bd delayed by j, and the
  // last move's column is the step response s_m = e_1 + ... + e_m delayed by N_C - 1. The sums
  // over the horizon then need one pass per lag instead of one per pair of moves: O(N_P N_C)
  // instead of MpcCondenser's O(N_P N_C^2) (the same sums, added in another order).
  bool rebuild(const RopeMotion& rope) {
    const LinearModel cm = hoisting_model(config.model, rope);
    model = discretize_zoh(cm, config.period_s);
    substep_model = discretize_zoh(cm, config.substep_period_s);
    CraneParams at_length = config.model;
    at_length.rope_length_m = rope.length_m;
    const double wn = pendulum_mode(at_length).natural_frequency_rad_s;
    const double l = rope.length_m;
    const double share =
        weights == SwayWeights::kScaledWithRope ? l / config.model.rope_length_m : 1.0;
    const double l1 = ocp.weight_sway_rate * share * share;
    const double la = ocp.weight_sway_angle * share;

    // The impulse and step responses (element m - 1 for m = 1..N_P) of the outputs the cost
    // weighs (payload speed y, sway rate, sway angle) and the constrained cart speed, and the rows
    // of Phi_m = Ad^m; the first N_C powers of Ad are kept for the state term below.
    Eigen::Vector4d e = model.Bd;
    Eigen::Vector4d step_sum = Eigen::Vector4d::Zero();
    Eigen::Matrix4d phi = Eigen::Matrix4d::Identity();
    Eigen::Matrix4d phi_terminal = Eigen::Matrix4d::Zero();  // Ad^K at the terminal step K
    for (int m = 1; m <= np; ++m) {
      if (m > 1) e = (model.Ad * e).eval();
      step_sum += e;
      const auto i = static_cast<Eigen::Index>(m - 1);
      if (m - 1 < nc) powers.block<4, 4>(0, 4 * i) = phi;
      phi = (model.Ad * phi).eval();
      if (m == ocp.terminal_step) phi_terminal = phi;
      impulse.y[i] = model.C.dot(e);
      impulse.v[i] = e[kCartVel];
      impulse.t[i] = e[kThetaDot];
      impulse.a[i] = e[kTheta];
      step.y[i] = model.C.dot(step_sum);
      step.v[i] = step_sum[kCartVel];
      step.t[i] = step_sum[kThetaDot];
      step.a[i] = step_sum[kTheta];
      py.row(i).noalias() = model.C * phi;
      pt.row(i) = phi.row(kThetaDot);
      pv.row(i) = phi.row(kCartVel);
      pa.row(i) = phi.row(kTheta);
    }
    const int last = nc - 1;           // the held move
    const int held_steps = np - last;  // the steps it acts on

    // H_N / 2 without the force weight. Moves j <= k < N_C - 1 at lag d = k - j: the sum over
    // m = 1..N_P - k of the cost's product of responses m + d and m, so one running sum of the
    // products per lag gives every k.
    for (int d = 0; d < last; ++d) {
      const int n = np - d;
      auto products = [&](int from, int count) {
        const auto ia = impulse.y.segment(from + d, count), ib = impulse.y.segment(from, count);
        return (
            ia.cwiseProduct(ib) +
            l1 * impulse.t.segment(from + d, count).cwiseProduct(impulse.t.segment(from, count)) +
            la * impulse.a.segment(from + d, count).cwiseProduct(impulse.a.segment(from, count)));
      };
      // k = N_P - m < N_C - 1 from m = N_P - N_C + 2 on: the terms before are summed at once.
      const int first = np - last + 1;
      double acc = products(0, first - 1).sum();
      for (int m = first; m <= n; ++m) {
        acc += products(m - 1, 1)[0];
        const int k = np - m;
        hn(k - d, k) = acc;
        hn(k, k - d) = acc;
      }
    }
    // The held move against move j: response m + N_C - 1 - j against the step response m.
    for (int j = 0; j <= last; ++j) {
      const Responses& r = j == last ? step : impulse;
      const int from = last - j;
      const double v = r.y.segment(from, held_steps).dot(step.y.head(held_steps)) +
                       l1 * r.t.segment(from, held_steps).dot(step.t.head(held_steps)) +
                       la * r.a.segment(from, held_steps).dot(step.a.head(held_steps));
      hn(j, last) = v;
      hn(last, j) = v;
    }

    const bool terminal = ocp.terminal_weight > 0.0 && ocp.terminal_step >= 1;
    Eigen::Matrix<double, 3, 4> pt_term = Eigen::Matrix<double, 3, 4>::Zero();
    if (terminal) {
      // The terminal rows (cart speed, l th', l wn th) of the prediction at step K.
      const int kt = ocp.terminal_step;
      for (int j = 0; j <= last; ++j) {
        const Responses& r = j == last ? step : impulse;
        const int at = kt - (j == last ? last : j) - 1;  // its response index at step K
        st_term(0, j) = at >= 0 ? r.v[at] : 0.0;
        st_term(1, j) = at >= 0 ? l * r.t[at] : 0.0;
        st_term(2, j) = at >= 0 ? l * wn * r.a[at] : 0.0;
      }
      pt_term.row(0) = phi_terminal.row(kCartVel);
      pt_term.row(1) = l * phi_terminal.row(kThetaDot);
      pt_term.row(2) = l * wn * phi_terminal.row(kTheta);
      // By hand: Eigen evaluates this small dynamic product into a heap temporary.
      for (int a = 0; a < nc; ++a) {
        for (int b = 0; b < nc; ++b) {
          hn(a, b) += ocp.terminal_weight * st_term.col(a).dot(st_term.col(b));
        }
      }
    }

    const double s = MpcCondenser::kForceScaleN;
    hn *= 2.0;
    hn.diagonal().array() += 2.0 * ocp.weight_force;
    hn *= s * s;
    cost_scale = hn.diagonal().maxCoeff();
    if (!(std::isfinite(cost_scale) && cost_scale > 0.0)) return false;
    for (int r = 0; r < nc; ++r) {
      qp.H(r, r) = hn(r, r) / cost_scale;
      for (int c2 = r + 1; c2 < nc; ++c2) {
        const double v = 0.5 * (hn(r, c2) / cost_scale + hn(c2, r) / cost_scale);
        qp.H(r, c2) = v;
        qp.H(c2, r) = v;
      }
    }

    // The constrained outputs (cart speed, sway angle) of each move, its response delayed, into
    // G's move columns (the slack columns, +-1, are constant).
    const int rows_v = soft ? 2 : 1;  // the blocks of cart-speed rows
    for (int j = 0; j <= last; ++j) {
      const Responses& r = j == last ? step : impulse;
      const int n = np - j;
      for (int block = 0; block < (soft ? 4 : 1); ++block) {
        auto col = qp.G.col(j).segment(block * np, np);
        col.head(j).setZero();
        col.tail(n) = s * (block < rows_v ? r.v : r.a).head(n);
      }
    }
    if (soft) {
      const double rho_v = 100.0 * np;
      const double lwn = l * wn > 0.0 ? l * wn : 1.0;
      const double rho_t = rho_v * lwn * lwn;
      qp.H(nc, nc) = 2.0 * rho_v / cost_scale;
      qp.H(nc + 1, nc + 1) = 2.0 * rho_t / cost_scale;
      g_const[nc] = rho_v / cost_scale;
      g_const[nc + 1] = rho_t / cost_scale;
    }

    // The state and reference terms of g: row j of Sy'Py + l1 St'Pt + la Sa'Pa. For j < N_C - 1
    // it is (the sum over m = 1..N_P - j of q_m) Ad^j, q_m the cost's rows of response m times
    // Phi_m (Phi_(m+j) = Phi_m Ad^j), so one running sum of q_m gives every j; the held move's
    // row is summed directly.
    const double k = 2.0 * s / cost_scale;
    Eigen::RowVector4d q_sum = Eigen::RowVector4d::Zero();
    double y_sum = 0.0;
    for (int m = 1; m <= np; ++m) {
      const auto i = static_cast<Eigen::Index>(m - 1);
      q_sum +=
          impulse.y[i] * py.row(i) + l1 * impulse.t[i] * pt.row(i) + la * impulse.a[i] * pa.row(i);
      y_sum += impulse.y[i];
      const int j = np - m;
      if (j < last) {
        fx.row(j).noalias() = k * (q_sum * powers.block<4, 4>(0, 4 * j));
        fw[j] = -k * (y_sum + ocp.weight_force * ocp.force_reference_ns_per_m);
      }
    }
    Eigen::RowVector4d held_sum = Eigen::RowVector4d::Zero();
    for (int m = 1; m <= held_steps; ++m) {
      const auto i = static_cast<Eigen::Index>(m - 1);
      const auto row = static_cast<Eigen::Index>(m + last - 1);
      held_sum +=
          step.y[i] * py.row(row) + l1 * step.t[i] * pt.row(row) + la * step.a[i] * pa.row(row);
    }
    fx.row(last) = k * held_sum;
    fw[last] =
        -k * (step.y.head(held_steps).sum() + ocp.weight_force * ocp.force_reference_ns_per_m);
    if (terminal) {
      for (int a = 0; a < nc; ++a) {
        for (int b = 0; b < 4; ++b) {
          fx(a, b) += k * ocp.terminal_weight * st_term.col(a).dot(pt_term.col(b));
        }
      }
    }
    return solver.set_matrices(qp.H, qp.G);
  }

  // MpcCondenser::update() on the rebuilt data.
  void update(const State& x, double w, Eigen::VectorXd& g_out, Eigen::VectorXd& lba,
              Eigen::VectorXd& uba) const {
    if (!rebuilt) {
      initial.update(x, w, g_out, lba, uba);
      return;
    }
    g_out.noalias() = fx * x;
    g_out.noalias() += w * fw;
    const double vmin = config.limits.cart_velocity_min_mps;
    const double vmax = config.limits.cart_velocity_max_mps;
    if (!soft) {
      uba.noalias() = -pv * x;
      lba = uba.array() + vmin;
      uba.array() += vmax;
      return;
    }
    g_out += g_const;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    uba.segment(0, np).noalias() = -pv * x;
    lba.segment(np, np) = uba.segment(0, np).array() + vmin;
    uba.segment(0, np).array() += vmax;
    lba.segment(0, np).setConstant(-kInf);
    uba.segment(np, np).setConstant(kInf);
    uba.segment(2 * np, np).noalias() = -pa * x;
    lba.segment(3 * np, np) = uba.segment(2 * np, np).array() - sway_max_rad;
    uba.segment(2 * np, np).array() += sway_max_rad;
    lba.segment(2 * np, np).setConstant(-kInf);
    uba.segment(3 * np, np).setConstant(kInf);
  }

  void forget_warm_start() {
    have_warm_start = false;
    solver.forget_warm_start();
  }

  MpcConfig config;
  SwayWeights weights;
  OcpSettings ocp;
  int substeps;
  RopeMotion built;
  DiscreteModel model;
  DiscreteModel substep_model;
  MpcCondenser initial;  // today's condensing, for the configured rope until the first rebuild
  QpStructure qp;        // the current H, G, lb, ub
  ActiveSetQpSolver solver;
  bool rebuilt = false;
  bool valid = true;  // false after a failed rebuild: the next step rebuilds again
  int np = 0, nc = 0, nz = 0;
  bool soft = false;
  double cost_scale = 1.0;
  double sway_max_rad = 0.0;
  // One output of the prediction per step: y = C x (payload speed), the cart speed, the sway rate
  // and angle.
  struct Responses {
    Eigen::VectorXd y, v, t, a;
    void resize(int n) {
      y.setZero(n);
      v.setZero(n);
      t.setZero(n);
      a.setZero(n);
    }
  };
  Responses impulse;  // to a unit force at step 1 only: e_m = Ad^(m-1) Bd
  Responses step;     // to a unit force held from step 1: s_m = e_1 + ... + e_m
  Eigen::Matrix<double, 4, Eigen::Dynamic> powers;  // Ad^j, j < N_C, side by side
  Eigen::Matrix<double, Eigen::Dynamic, 4> py, pt, pv, pa;
  Eigen::Matrix<double, 3, Eigen::Dynamic> st_term;
  Eigen::MatrixXd hn;
  Eigen::Matrix<double, Eigen::Dynamic, 4> fx;
  Eigen::VectorXd fw, g_const;
  Eigen::VectorXd g, lbA, ubA;
  Eigen::VectorXd z;
  Eigen::VectorXd fallback;
  bool have_warm_start = false;
};

HoistingMpc::HoistingMpc(const MpcConfig& config, SwayWeights weights)
    : impl_(std::make_unique<Impl>(config, weights)) {}
HoistingMpc::~HoistingMpc() = default;

void HoistingMpc::reset() { impl_->forget_warm_start(); }
void HoistingMpc::adopt_warm_start(const HoistingMpc& previous) {
  Impl& s = *impl_;
  const Impl& p = *previous.impl_;
  if (p.z.size() != s.z.size() || p.lbA.size() != s.lbA.size()) {
    throw std::invalid_argument("hoisting MPC: a warm start from a plan of other sizes");
  }
  s.z = p.z;
  s.have_warm_start = p.have_warm_start;
  s.solver.adopt_warm_start(p.solver);
}
const MpcConfig& HoistingMpc::config() const { return impl_->config; }
const RopeMotion& HoistingMpc::built_for() const { return impl_->built; }
const QpStructure& HoistingMpc::structure() const { return impl_->qp; }
const DiscreteModel& HoistingMpc::model() const { return impl_->model; }
void HoistingMpc::update(const State& x, double reference_mps, Eigen::VectorXd& g,
                         Eigen::VectorXd& lbA, Eigen::VectorXd& ubA) const {
  impl_->update(x, reference_mps, g, lbA, ubA);
}

// Mpc::step (mpc.cpp) with the rebuild in front.
SolveStatus HoistingMpc::step(const State& x, double reference_mps, const RopeMotion& rope,
                              MpcPlan& plan) {
  Impl& s = *impl_;
  const int nc = s.nc;
  const Limits& limits = s.config.limits;
  plan = MpcPlan{};
  plan.control_horizon = nc;
  plan.substeps = s.substeps;
  const bool rope_ok = std::isfinite(rope.length_m) && rope.length_m > 0.0 &&
                       rope.length_m <= kMaxRopeLengthM && std::isfinite(rope.rate_mps) &&
                       std::isfinite(rope.accel_mps2);
  if (!x.allFinite() || !std::isfinite(reference_mps) || !rope_ok) {
    plan.status = SolveStatus::kNonFiniteInput;
    return plan.status;
  }
  if (!s.valid || !same_rope(rope, s.built)) {
    s.built = rope;
    s.rebuilt = true;
    s.valid = s.rebuild(rope);
    if (!s.valid) {
      s.forget_warm_start();
      plan.status = SolveStatus::kSolverError;
      return plan.status;
    }
  }

  s.update(x, reference_mps, s.g, s.lbA, s.ubA);
  if (s.have_warm_start) {
    for (int i = 0; i + 1 < nc; ++i) s.z[i] = s.z[i + 1];
    s.z.tail(s.z.size() - nc).setZero();
  } else {
    s.z.setZero();
  }
  const QpStructure& qp = s.qp;
  s.z = s.z.cwiseMax(qp.lb).cwiseMin(qp.ub);
  s.fallback = s.z;

  int iterations = 0;
  const SolveStatus status = s.solver.solve(s.g, s.lbA, s.ubA, s.z, iterations);
  const bool usable = status != SolveStatus::kSolverError &&
                      status != SolveStatus::kNonFiniteInput && s.z.allFinite();
  if (!usable) s.z = s.fallback;
  s.z = s.z.cwiseMax(qp.lb).cwiseMin(qp.ub);
  s.have_warm_start = status == SolveStatus::kOptimal;
  if (!s.have_warm_start) s.forget_warm_start();

  plan.status = status;
  plan.iterations = iterations;
  const double scale = MpcCondenser::kForceScaleN;
  for (int i = 0; i < nc; ++i) {
    plan.forces_n[static_cast<std::size_t>(i)] =
        std::clamp(s.z[i] * scale, limits.force_min_n, limits.force_max_n);
  }
  plan.force_n = plan.forces_n[0];

  const State next = s.model.Ad * x + s.model.Bd * plan.force_n;
  plan.cart_velocity_next_mps = next[kCartVel];
  State sub = x;
  for (int j = 0; j < s.substeps; ++j) {
    sub = s.substep_model.Ad * sub + s.substep_model.Bd * plan.force_n;
    plan.substep_cart_velocity_mps[static_cast<std::size_t>(j)] = sub[kCartVel];
  }
  return status;
}

}  // namespace antisway::control
