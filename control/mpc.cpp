#include "control/mpc.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "control/active_set_qp_solver.hpp"
#include "control/ipopt_qp_solver.hpp"
#include "control/mpc_condenser.hpp"
#include "control/pendulum_mode.hpp"

namespace antisway::control {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("MPC config: " + what);
}

const MpcConfig& validated(const MpcConfig& c) {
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

OcpSettings ocp_settings(const MpcConfig& c) {
  OcpSettings o{c.prediction_horizon, c.control_horizon, c.weight_sway_rate, c.weight_force,
                c.weight_sway_angle};
  // l and wn for the terminal rows and the soft sway rows' penalty (unused without either).
  o.rope_length_m = c.model.rope_length_m;
  o.natural_frequency_rad_s = pendulum_mode(c.model).natural_frequency_rad_s;
  o.force_reference_ns_per_m = c.force_reference_ns_per_m;
  if (c.terminal_weight > 0.0) {
    o.terminal_step = c.terminal_step;
    o.terminal_weight = c.terminal_weight;
  }
  return o;
}

}  // namespace

struct Mpc::Impl {
  explicit Impl(const MpcConfig& c)
      : config(validated(c)),
        model(discretize_zoh(continuous_model(c.model), c.period_s)),
        substep_model(discretize_zoh(continuous_model(c.model), c.substep_period_s)),
        substeps(static_cast<int>(std::round(c.period_s / c.substep_period_s))),
        condenser(model, ocp_settings(c), c.limits) {
    const QpStructure& qp = condenser.structure();
    if (c.solver == QpSolverKind::kIpopt) {
      solver = std::make_unique<IpoptQpSolver>(
          qp, IpoptQpSolver::Options{.max_iterations = c.max_iterations});
    } else {
      // The soft rows quadruple the general constraints (4 N_P) and many become active together
      // on a long swing-limited press; an active-set method changes one constraint per
      // iteration, so its cap must at least cover the variables and rows once (without the soft
      // rows the configured cap, as before).
      const int cap = condenser.soft()
                          ? std::max(c.max_iterations, condenser.num_variables() +
                                                           condenser.num_general_constraints())
                          : c.max_iterations;
      auto active_set = std::make_unique<ActiveSetQpSolver>(qp, cap);
      active_set_solver = active_set.get();
      solver = std::move(active_set);
    }
    const int n = condenser.num_variables();
    const int m = condenser.num_general_constraints();
    g.setZero(n);
    lbA.setZero(m);
    ubA.setZero(m);
    z.setZero(n);
    fallback.setZero(n);
  }

  void forget_warm_start() {
    have_warm_start = false;
    if (active_set_solver != nullptr) active_set_solver->forget_warm_start();
  }

  MpcConfig config;
  DiscreteModel model;
  DiscreteModel substep_model;
  int substeps;
  MpcCondenser condenser;
  std::unique_ptr<QpSolver> solver;
  ActiveSetQpSolver* active_set_solver = nullptr;
  Eigen::VectorXd g, lbA, ubA;
  Eigen::VectorXd z;         // decision variable (kN): warm start in, solution out
  Eigen::VectorXd fallback;  // the warm start, kept in case the solver returns nothing usable
  bool have_warm_start = false;
};

Mpc::Mpc(const MpcConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Mpc::~Mpc() = default;

void Mpc::reset() { impl_->forget_warm_start(); }

void Mpc::adopt_warm_start(const Mpc& previous) {
  Impl& s = *impl_;
  const Impl& p = *previous.impl_;
  if (p.z.size() != s.z.size() || p.lbA.size() != s.lbA.size()) {
    throw std::invalid_argument("MPC: a warm start from a plan of other sizes");
  }
  s.z = p.z;
  s.have_warm_start = p.have_warm_start;
  if (s.active_set_solver != nullptr && p.active_set_solver != nullptr) {
    s.active_set_solver->adopt_warm_start(*p.active_set_solver);
  } else if (s.active_set_solver != nullptr) {
    s.active_set_solver->forget_warm_start();
  }
}

const MpcConfig& Mpc::config() const { return impl_->config; }

SolveStatus Mpc::step(const State& x, double reference_mps, MpcPlan& plan) {
  Impl& s = *impl_;
  const int nc = s.condenser.num_moves();
  const Limits& limits = s.config.limits;
  plan = MpcPlan{};
  plan.control_horizon = nc;
  plan.substeps = s.substeps;
  if (!x.allFinite() || !std::isfinite(reference_mps)) {
    plan.status = SolveStatus::kNonFiniteInput;
    return plan.status;
  }

  s.condenser.update(x, reference_mps, s.g, s.lbA, s.ubA);
  // Warm start: the previous sequence shifted by one period, its last input held.
  if (s.have_warm_start) {
    for (int i = 0; i + 1 < nc; ++i) s.z[i] = s.z[i + 1];
    s.z.tail(s.z.size() - nc).setZero();  // the slacks (soft rows) start from 0
  } else {
    s.z.setZero();
  }
  const QpStructure& qp = s.condenser.structure();
  s.z = s.z.cwiseMax(qp.lb).cwiseMin(qp.ub);
  s.fallback = s.z;

  int iterations = 0;
  const SolveStatus status = s.solver->solve(s.g, s.lbA, s.ubA, s.z, iterations);
  const bool usable = status != SolveStatus::kSolverError &&
                      status != SolveStatus::kNonFiniteInput && s.z.allFinite();
  if (!usable) s.z = s.fallback;
  s.z = s.z.cwiseMax(qp.lb).cwiseMin(qp.ub);
  s.have_warm_start = status == SolveStatus::kOptimal;
  if (!s.have_warm_start) s.forget_warm_start();

  plan.status = status;
  plan.iterations = iterations;
  const double scale = s.condenser.force_scale_n();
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
