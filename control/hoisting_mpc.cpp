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
  explicit Impl(const MpcConfig& c)
      : config(validated(c)),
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
    sy.setZero(np, nc);
    st.setZero(np, nc);
    sv.setZero(np, nc);
    sa.setZero(np, nc);
    py.setZero(np, 4);
    pt.setZero(np, 4);
    pv.setZero(np, 4);
    pa.setZero(np, 4);
    gamma.setZero(4, nc);
    gamma_next.setZero(4, nc);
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

  // The condensing of MpcCondenser's constructor at `rope`, into the buffers sized above.
  bool rebuild(const RopeMotion& rope) {
    const LinearModel cm = hoisting_model(config.model, rope);
    model = discretize_zoh(cm, config.period_s);
    substep_model = discretize_zoh(cm, config.substep_period_s);
    CraneParams at_length = config.model;
    at_length.rope_length_m = rope.length_m;
    const double wn = pendulum_mode(at_length).natural_frequency_rad_s;
    const double l = rope.length_m;

    Eigen::Matrix<double, 3, 4> terminal_rows = Eigen::Matrix<double, 3, 4>::Zero();
    terminal_rows(0, kCartVel) = 1.0;
    terminal_rows(1, kThetaDot) = l;
    terminal_rows(2, kTheta) = l * wn;
    Eigen::Matrix<double, 3, 4> pt_term = Eigen::Matrix<double, 3, 4>::Zero();
    const bool terminal = ocp.terminal_weight > 0.0;
    Eigen::Matrix4d phi = Eigen::Matrix4d::Identity();
    gamma.setZero();
    for (int i = 1; i <= np; ++i) {
      gamma_next.noalias() = model.Ad * gamma;
      gamma.swap(gamma_next);
      gamma.col(std::min(i - 1, nc - 1)) += model.Bd;
      phi = (model.Ad * phi).eval();
      sy.row(i - 1).noalias() = model.C * gamma;
      st.row(i - 1) = gamma.row(kThetaDot);
      sv.row(i - 1) = gamma.row(kCartVel);
      sa.row(i - 1) = gamma.row(kTheta);
      py.row(i - 1).noalias() = model.C * phi;
      pt.row(i - 1) = phi.row(kThetaDot);
      pv.row(i - 1) = phi.row(kCartVel);
      pa.row(i - 1) = phi.row(kTheta);
      if (terminal && i == ocp.terminal_step) {
        st_term.noalias() = terminal_rows * gamma;
        pt_term.noalias() = terminal_rows * phi;
      }
    }

    const double s = MpcCondenser::kForceScaleN;
    const double l1 = ocp.weight_sway_rate;
    const double la = ocp.weight_sway_angle;
    hn.noalias() = sy.transpose() * sy;
    hn.noalias() += l1 * (st.transpose() * st);
    hn.noalias() += la * (sa.transpose() * sa);
    if (terminal) {
      // By hand: Eigen evaluates this small dynamic product into a heap temporary.
      for (int a = 0; a < nc; ++a) {
        for (int b = 0; b < nc; ++b) {
          hn(a, b) += ocp.terminal_weight * st_term.col(a).dot(st_term.col(b));
        }
      }
    }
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
    if (!soft) {
      qp.G.noalias() = s * sv;
    } else {
      const double rho_v = 100.0 * np;
      const double lwn = l * wn > 0.0 ? l * wn : 1.0;
      const double rho_t = rho_v * lwn * lwn;
      qp.H(nc, nc) = 2.0 * rho_v / cost_scale;
      qp.H(nc + 1, nc + 1) = 2.0 * rho_t / cost_scale;
      g_const[nc] = rho_v / cost_scale;
      g_const[nc + 1] = rho_t / cost_scale;
      // The slack columns (+-1) are constant: only the move columns change.
      qp.G.block(0, 0, np, nc).noalias() = s * sv;
      qp.G.block(np, 0, np, nc).noalias() = s * sv;
      qp.G.block(2 * np, 0, np, nc).noalias() = s * sa;
      qp.G.block(3 * np, 0, np, nc).noalias() = s * sa;
    }
    const double k = 2.0 * s / cost_scale;
    fx.topRows(nc).noalias() = sy.transpose() * py;
    fx.topRows(nc).noalias() += l1 * (st.transpose() * pt);
    fx.topRows(nc).noalias() += la * (sa.transpose() * pa);
    if (terminal) {
      for (int a = 0; a < nc; ++a) {
        for (int b = 0; b < 4; ++b) {
          fx(a, b) += ocp.terminal_weight * st_term.col(a).dot(pt_term.col(b));
        }
      }
    }
    fx.topRows(nc) *= k;
    for (int j = 0; j < nc; ++j) {
      fw[j] = -k * (sy.col(j).sum() + ocp.weight_force * ocp.force_reference_ns_per_m);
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
  Eigen::MatrixXd sy, st, sv, sa;
  Eigen::Matrix<double, Eigen::Dynamic, 4> py, pt, pv, pa;
  Eigen::Matrix<double, 4, Eigen::Dynamic> gamma, gamma_next;
  Eigen::Matrix<double, 3, Eigen::Dynamic> st_term;
  Eigen::MatrixXd hn;
  Eigen::Matrix<double, Eigen::Dynamic, 4> fx;
  Eigen::VectorXd fw, g_const;
  Eigen::VectorXd g, lbA, ubA;
  Eigen::VectorXd z;
  Eigen::VectorXd fallback;
  bool have_warm_start = false;
};

HoistingMpc::HoistingMpc(const MpcConfig& config) : impl_(std::make_unique<Impl>(config)) {}
HoistingMpc::~HoistingMpc() = default;

void HoistingMpc::reset() { impl_->forget_warm_start(); }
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
