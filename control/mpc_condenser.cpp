#include "control/mpc_condenser.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace antisway::control {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("MPC condenser: " + what);
}

}  // namespace

MpcCondenser::MpcCondenser(const DiscreteModel& model, const OcpSettings& ocp,
                           const Limits& limits) {
  const int np = ocp.prediction_horizon;
  const int nc = ocp.control_horizon;
  require(np >= 1, "prediction_horizon must be >= 1, got " + std::to_string(np));
  require(nc >= 1 && nc <= np,
          "control_horizon must be in [1, prediction_horizon], got " + std::to_string(nc));
  require(std::isfinite(ocp.weight_sway_rate) && ocp.weight_sway_rate >= 0.0,
          "weight_sway_rate must be finite and >= 0");
  require(std::isfinite(ocp.weight_sway_angle) && ocp.weight_sway_angle >= 0.0,
          "weight_sway_angle must be finite and >= 0");
  require(std::isfinite(ocp.weight_force) && ocp.weight_force > 0.0,
          "weight_force must be finite and > 0 (it keeps the QP strictly convex)");
  require(std::isfinite(ocp.force_reference_ns_per_m) && ocp.force_reference_ns_per_m >= 0.0,
          "force_reference_ns_per_m must be finite and >= 0");
  require(!std::isnan(limits.force_min_n) && !std::isnan(limits.force_max_n) &&
              limits.force_min_n < limits.force_max_n,
          "force limits must satisfy force_min_n < force_max_n");
  require(!std::isnan(limits.cart_velocity_min_mps) && !std::isnan(limits.cart_velocity_max_mps) &&
              limits.cart_velocity_min_mps < limits.cart_velocity_max_mps,
          "velocity limits must satisfy cart_velocity_min_mps < cart_velocity_max_mps");
  require(model.Ad.allFinite() && model.Bd.allFinite() && model.C.allFinite(),
          "discrete model is not finite");

  // Row i-1 of the prediction matrices: x(k+i) = Phi_i x(k) + Gamma_i U (U in N).
  // Gamma_i = Ad Gamma_{i-1} + Bd e_{min(i-1, Nc-1)}' : the input at step i-1 is held after Nc.
  const Eigen::RowVector4d thd = Eigen::RowVector4d::Unit(kThetaDot);
  const Eigen::RowVector4d xd = Eigen::RowVector4d::Unit(kCartVel);
  const Eigen::RowVector4d th = Eigen::RowVector4d::Unit(kTheta);
  Eigen::MatrixXd sy(np, nc), st(np, nc), sv(np, nc), sa(np, nc);
  Eigen::Matrix<double, Eigen::Dynamic, 4> py(np, 4), pt(np, 4), pv(np, 4), pa(np, 4);
  Eigen::Matrix4d phi = Eigen::Matrix4d::Identity();
  Eigen::Matrix<double, 4, Eigen::Dynamic> gamma =
      Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, nc);
  const bool terminal = ocp.terminal_weight > 0.0;
  require(!terminal || (ocp.terminal_step >= 1 && ocp.terminal_step <= np),
          "terminal_step must be in [1, prediction_horizon]");
  require(std::isfinite(ocp.terminal_weight) && ocp.terminal_weight >= 0.0,
          "terminal_weight must be finite and >= 0");
  // Terminal rows: cart velocity, l theta_dot, l wn theta at the terminal step.
  Eigen::Matrix<double, 3, 4> terminal_rows = Eigen::Matrix<double, 3, 4>::Zero();
  terminal_rows(0, kCartVel) = 1.0;
  terminal_rows(1, kThetaDot) = ocp.rope_length_m;
  terminal_rows(2, kTheta) = ocp.rope_length_m * ocp.natural_frequency_rad_s;
  Eigen::MatrixXd st_term = Eigen::MatrixXd::Zero(3, nc);
  Eigen::Matrix<double, 3, 4> pt_term = Eigen::Matrix<double, 3, 4>::Zero();
  for (int i = 1; i <= np; ++i) {
    gamma = model.Ad * gamma;
    gamma.col(std::min(i - 1, nc - 1)) += model.Bd;
    phi = model.Ad * phi;
    sy.row(i - 1) = model.C * gamma;
    st.row(i - 1) = thd * gamma;
    sv.row(i - 1) = xd * gamma;
    sa.row(i - 1) = th * gamma;
    py.row(i - 1) = model.C * phi;
    pt.row(i - 1) = thd * phi;
    pv.row(i - 1) = xd * phi;
    pa.row(i - 1) = th * phi;
    if (terminal && i == ocp.terminal_step) {
      st_term = terminal_rows * gamma;
      pt_term = terminal_rows * phi;
    }
  }

  // Cost (7) in U [N]:  U'(Sy'Sy + l1 St'St + lu I)U + 2U'(Sy'Py x - Sy'1 w + l1 St'Pt x) + const,
  // i.e. 1/2 U'H_N U + g_N'U with H_N = 2(...). With U = s z and the cost divided by c:
  // H = s^2 H_N / c, g = s g_N / c.
  const double s = kForceScaleN;
  const double l1 = ocp.weight_sway_rate;
  const double la = ocp.weight_sway_angle;
  Eigen::MatrixXd h_n =
      2.0 * (sy.transpose() * sy + l1 * st.transpose() * st + la * sa.transpose() * sa);
  h_n.diagonal().array() += 2.0 * ocp.weight_force;
  if (terminal) h_n += 2.0 * ocp.terminal_weight * st_term.transpose() * st_term;
  const Eigen::MatrixXd h_z = s * s * h_n;
  cost_scale_ = h_z.diagonal().maxCoeff();
  require(std::isfinite(cost_scale_) && cost_scale_ > 0.0, "condensed Hessian is degenerate");

  require(std::isfinite(limits.sway_max_deg) && limits.sway_max_deg >= 0.0,
          "sway_max_deg must be finite and >= 0");
  soft_ = limits.sway_max_deg > 0.0;
  num_moves_ = nc;
  const int nz = soft_ ? nc + 2 : nc;
  structure_.H = Eigen::MatrixXd::Zero(nz, nz);
  structure_.H.topLeftCorner(nc, nc) = h_z / cost_scale_;
  structure_.H = 0.5 * (structure_.H + structure_.H.transpose()).eval();  // exact symmetry
  structure_.lb = Eigen::VectorXd::Zero(nz);
  structure_.ub = Eigen::VectorXd::Constant(nz, std::numeric_limits<double>::infinity());
  structure_.lb.head(nc).setConstant(limits.force_min_n / s);
  structure_.ub.head(nc).setConstant(limits.force_max_n / s);
  g_const_ = Eigen::VectorXd::Zero(nz);
  if (!soft_) {
    structure_.G = s * sv;
  } else {
    // A violation of the velocity limit by s_v over the whole horizon costs as much as a
    // payload-speed error of 10 s_v held for N_P steps (cost (7)'s own units, (m/s)^2), plus
    // the same linear term (the penalty is exact for small violations); a sway violation
    // s_theta is written as the payload speed l wn s_theta of that swing.
    const double rho_v = 100.0 * np;
    const double lwn = ocp.rope_length_m > 0.0 && ocp.natural_frequency_rad_s > 0.0
                           ? ocp.rope_length_m * ocp.natural_frequency_rad_s
                           : 1.0;
    const double rho_t = rho_v * lwn * lwn;
    structure_.H(nc, nc) = 2.0 * rho_v / cost_scale_;
    structure_.H(nc + 1, nc + 1) = 2.0 * rho_t / cost_scale_;
    g_const_[nc] = rho_v / cost_scale_;
    g_const_[nc + 1] = rho_t / cost_scale_;
    structure_.G = Eigen::MatrixXd::Zero(4 * np, nz);
    structure_.G.block(0, 0, np, nc) = s * sv;
    structure_.G.block(np, 0, np, nc) = s * sv;
    structure_.G.block(2 * np, 0, np, nc) = s * sa;
    structure_.G.block(3 * np, 0, np, nc) = s * sa;
    structure_.G.block(0, nc, np, 1).setConstant(-1.0);
    structure_.G.block(np, nc, np, 1).setConstant(1.0);
    structure_.G.block(2 * np, nc + 1, np, 1).setConstant(-1.0);
    structure_.G.block(3 * np, nc + 1, np, 1).setConstant(1.0);
    sway_from_state_ = pa;
    sway_max_rad_ = limits.sway_max_deg * std::numbers::pi / 180.0;
  }
  g_from_state_ = Eigen::Matrix<double, Eigen::Dynamic, 4>::Zero(nz, 4);
  g_from_state_.topRows(nc) =
      (2.0 * s / cost_scale_) *
      (sy.transpose() * py + l1 * st.transpose() * pt + la * sa.transpose() * pa);
  if (terminal) {
    g_from_state_.topRows(nc) +=
        (2.0 * s / cost_scale_) * ocp.terminal_weight * st_term.transpose() * pt_term;
  }
  g_from_reference_ = Eigen::VectorXd::Zero(nz);
  g_from_reference_.head(nc) =
      (-2.0 * s / cost_scale_) *
      (sy.transpose() * Eigen::VectorXd::Ones(np) +
       ocp.weight_force * ocp.force_reference_ns_per_m * Eigen::VectorXd::Ones(nc));
  velocity_from_state_ = pv;
  velocity_min_mps_ = limits.cart_velocity_min_mps;
  velocity_max_mps_ = limits.cart_velocity_max_mps;
}

void MpcCondenser::update(const State& x, double reference_mps, Eigen::VectorXd& g,
                          Eigen::VectorXd& lbA, Eigen::VectorXd& ubA) const {
  g.noalias() = g_from_state_ * x;
  g.noalias() += reference_mps * g_from_reference_;
  if (!soft_) {
    ubA.noalias() = -velocity_from_state_ * x;  // -Pv x, shared by both bounds
    lbA = ubA.array() + velocity_min_mps_;
    ubA.array() += velocity_max_mps_;
    return;
  }
  g += g_const_;
  const Eigen::Index np = velocity_from_state_.rows();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  ubA.segment(0, np).noalias() = -velocity_from_state_ * x;
  lbA.segment(np, np) = ubA.segment(0, np).array() + velocity_min_mps_;
  ubA.segment(0, np).array() += velocity_max_mps_;
  lbA.segment(0, np).setConstant(-kInf);
  ubA.segment(np, np).setConstant(kInf);
  ubA.segment(2 * np, np).noalias() = -sway_from_state_ * x;
  lbA.segment(3 * np, np) = ubA.segment(2 * np, np).array() - sway_max_rad_;
  ubA.segment(2 * np, np).array() += sway_max_rad_;
  lbA.segment(2 * np, np).setConstant(-kInf);
  ubA.segment(3 * np, np).setConstant(kInf);
}

}  // namespace antisway::control
