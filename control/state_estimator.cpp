#include "control/state_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace antisway::control {
namespace {

// Augmented state z = (x, x', theta, theta', d, theta[k-1], ..., theta[k-D-A]): the drive's model
// state, the unmodelled force d, and the last D + A values of theta (D the sensor's own delay, A
// the most periods its answer may straddle ticks by), so that a reading delayed by D + a periods is
// an ordinary measurement of entry D + a.
//
// Why augmentation (and not re-propagating from a stored past estimate): the history entries are
// states of the same filter, so a late sample corrects the present through the steady-state
// cross-covariances, with a gain solved for its own lag, and ages that change from tick to tick
// need no replay. An age of 0 leaves the filter exactly as it was (the extra entries are delays
// nothing reads), and the per-tick cost grows by A entries.
//
// Only the inclinometer's reading has an age: the drive's answers correct the filter only when they
// answer the last SYNC (the caller's SyncAnswers), because a position a period old taken as
// current is v T off against micrometres of noise, while a straddled slope a period old is off by
// theta' T, well inside the inclinometer's noise, and still worth taking at its true lag. One gain
// is solved for each slope age (the drive on time) and one for the drive alone: A + 2 solves of
// about a millisecond each at construction, which the retuner pays on the MPC thread.

constexpr int kCore = 5;
constexpr int kForce = 4;

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("StateEstimator: " + what);
}

bool positive_finite(double v) { return v > 0.0 && std::isfinite(v); }
bool non_negative_finite(double v) { return v >= 0.0 && std::isfinite(v); }

// Steady-state Kalman gain for the prior covariance of x[k+1] = F x[k] + w, y = H x + v. The
// filter Riccati equation P = F P F' - F P H' (H P H' + R)^-1 H P F' + Q is solved by the
// structure-preserving doubling algorithm: each iteration doubles the horizon, so lightly damped
// modes that are barely observable (the pendulum seen from the drive alone) converge in a few
// dozen iterations where plain iteration needs hundreds of thousands.
Eigen::MatrixXd steady_state_gain(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Q,
                                  const Eigen::MatrixXd& H, const Eigen::MatrixXd& R) {
  const Eigen::Index n = F.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd a = F.transpose();
  Eigen::MatrixXd g = H.transpose() * R.inverse() * H;
  Eigen::MatrixXd h = Q;
  for (int iteration = 0; iteration < 200; ++iteration) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> w(I + g * h);
    const Eigen::MatrixXd w_a = w.solve(a);
    const Eigen::MatrixXd w_g = w.solve(g);
    Eigen::MatrixXd h_next = h + a.transpose() * h * w_a;
    g = g + a * w_g * a.transpose();
    a = a * w_a;
    h_next = 0.5 * (h_next + h_next.transpose());
    g = 0.5 * (g + g.transpose());
    if (!h_next.allFinite()) break;
    const double change = (h_next - h).norm();
    h = h_next;
    if (change <= 1e-14 * h.norm()) {
      const Eigen::MatrixXd S = H * h * H.transpose() + R;
      return h * H.transpose() * S.inverse();
    }
  }
  throw std::invalid_argument(
      "StateEstimator: the Riccati equation has no solution (check the noise parameters)");
}

}  // namespace

struct StateEstimator::Impl {
  int delay = 0;    // the sensor's own, D
  int max_age = 0;  // A
  int history = 0;  // D + A
  int n = kCore;
  Eigen::Matrix<double, kCore, kCore> core_transition;  // [[Ad, Bd], [0, 1 or 0]]
  Eigen::Matrix<double, kCore, 1> core_input;           // [Bd; 0]
  Eigen::VectorXd z;                                    // augmented state, sized once
  // n x 3 (position, velocity, theta), one per slope age 0..A.
  std::vector<Eigen::MatrixXd> gain_all;
  Eigen::MatrixXd gain_drive;  // n x 2 (position, velocity)

  int theta_index(int lag) const { return lag == 0 ? kTheta : kCore + lag - 1; }
};

StateEstimator::StateEstimator(const EstimatorConfig& c) : impl_(std::make_unique<Impl>()) {
  require(positive_finite(c.period_s), "period_s must be positive");
  require(positive_finite(c.cart_position_noise_m), "cart_position_noise_m must be positive");
  require(positive_finite(c.cart_velocity_noise_mps), "cart_velocity_noise_mps must be positive");
  require(positive_finite(c.theta_noise_rad), "theta_noise_rad must be positive");
  require(c.theta_delay_steps >= 0 && c.theta_delay_steps <= 1000,
          "theta_delay_steps must be in [0, 1000]");
  require(non_negative_finite(c.force_noise_n), "force_noise_n must be non-negative");
  require(non_negative_finite(c.force_drift_n_per_sqrt_s),
          "force_drift_n_per_sqrt_s must be non-negative");
  require(non_negative_finite(c.theta_accel_noise_rad_s2),
          "theta_accel_noise_rad_s2 must be non-negative");
  require(c.max_theta_age_steps >= 0 && c.max_theta_age_steps <= 100,
          "max_theta_age_steps must be in [0, 100]");

  Impl& m = *impl_;
  const DiscreteModel d = discretize_zoh(continuous_model(c.model), c.period_s);
  const bool estimate_force = c.force_drift_n_per_sqrt_s > 0.0;
  m.delay = c.theta_delay_steps;
  m.max_age = c.max_theta_age_steps;
  m.history = m.delay + m.max_age;
  m.n = kCore + m.history;
  m.core_transition.setZero();
  m.core_transition.topLeftCorner<4, 4>() = d.Ad;
  m.core_transition.block<4, 1>(0, kForce) = d.Bd;
  m.core_transition(kForce, kForce) = estimate_force ? 1.0 : 0.0;
  m.core_input.setZero();
  m.core_input.head<4>() = d.Bd;

  const int n = m.n;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(n, n);
  F.topLeftCorner<kCore, kCore>() = m.core_transition;
  if (m.history > 0) F(kCore, kTheta) = 1.0;
  for (int i = 1; i < m.history; ++i) F(kCore + i, kCore + i - 1) = 1.0;

  // Process noise: a white unmodelled force over each period, the random walk of d, and a white
  // theta'' for what the linear pendulum misses; tiny terms keep Q positive definite on the core.
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  const Eigen::Vector4d bd = d.Bd;
  Q.topLeftCorner<4, 4>() = bd * bd.transpose() * (c.force_noise_n * c.force_noise_n);
  const double T = c.period_s;
  const double qa = c.theta_accel_noise_rad_s2 * c.theta_accel_noise_rad_s2;
  Q(kTheta, kTheta) += qa * T * T * T * T / 4.0;
  Q(kTheta, kThetaDot) += qa * T * T * T / 2.0;
  Q(kThetaDot, kTheta) += qa * T * T * T / 2.0;
  Q(kThetaDot, kThetaDot) += qa * T * T;
  Q(kForce, kForce) =
      estimate_force ? c.force_drift_n_per_sqrt_s * c.force_drift_n_per_sqrt_s * T : 0.0;
  for (int i = 0; i < 4; ++i) Q(i, i) += 1e-16;

  Eigen::MatrixXd H_all = Eigen::MatrixXd::Zero(3, n);
  H_all(0, kCartPos) = 1.0;
  H_all(1, kCartVel) = 1.0;
  Eigen::MatrixXd R_all = Eigen::MatrixXd::Zero(3, 3);
  R_all(0, 0) = c.cart_position_noise_m * c.cart_position_noise_m;
  R_all(1, 1) = c.cart_velocity_noise_mps * c.cart_velocity_noise_mps;
  R_all(2, 2) = c.theta_noise_rad * c.theta_noise_rad;
  // Each gain is the steady state of a filter that always sees its slope this old: for an age that
  // changes rarely (a sensor whose answers straddle ticks for a while) nearly optimal, and it never
  // reads a lag the history does not hold.
  for (int theta_age = 0; theta_age <= m.max_age; ++theta_age) {
    H_all(2, m.theta_index(m.delay + theta_age)) = 1.0;
    m.gain_all.push_back(steady_state_gain(F, Q, H_all, R_all));
    H_all.row(2).setZero();
  }
  m.gain_drive = steady_state_gain(F, Q, H_all.topRows(2), R_all.topLeftCorner(2, 2));

  m.z = Eigen::VectorXd::Zero(n);
  reset(State::Zero());
}

StateEstimator::~StateEstimator() = default;

void StateEstimator::reset(const State& x0) {
  Impl& m = *impl_;
  m.z.setZero();
  m.z.head<4>() = x0;
  // The pendulum is assumed to have been at this angle for the whole delay window, the cart here
  // at this speed (a reset is where the estimate starts; the past is not known better).
  for (int i = 0; i < m.history; ++i) m.z(kCore + i) = x0(kTheta);
}

void StateEstimator::adopt_state(const StateEstimator& other) {
  if (other.impl_->z.size() != impl_->z.size()) {
    throw std::invalid_argument(
        "StateEstimator::adopt_state: the filters' inclinometer delays or force states differ");
  }
  impl_->z = other.impl_->z;
}

int StateEstimator::max_theta_age_steps() const { return impl_->max_age; }

void StateEstimator::predict(double force_n) {
  Impl& m = *impl_;
  if (!std::isfinite(force_n)) force_n = 0.0;  // a bad input must not poison the state
  // Shift the history (oldest first), then advance the model.
  for (int i = m.history - 1; i > 0; --i) m.z(kCore + i) = m.z(kCore + i - 1);
  if (m.history > 0) m.z(kCore) = m.z(kTheta);
  const Eigen::Matrix<double, kCore, 1> core = m.z.head<kCore>();
  m.z.head<kCore>() = m.core_transition * core + m.core_input * force_n;
}

void StateEstimator::correct(double cart_position_m, double cart_velocity_mps, double theta_rad,
                             bool theta_valid) {
  correct(cart_position_m, cart_velocity_mps, theta_rad, theta_valid, 0);
}

void StateEstimator::correct(double cart_position_m, double cart_velocity_mps, double theta_rad,
                             bool theta_valid, int theta_age_periods) {
  Impl& m = *impl_;
  // Non-finite drive readings skip the whole update; a non-finite angle skips the inclinometer.
  if (!std::isfinite(cart_position_m) || !std::isfinite(cart_velocity_mps)) return;
  const double e_pos = cart_position_m - m.z(kCartPos);
  const double e_vel = cart_velocity_mps - m.z(kCartVel);
  if (theta_valid && std::isfinite(theta_rad)) {
    const int age = std::clamp(theta_age_periods, 0, m.max_age);
    const Eigen::MatrixXd& gain = m.gain_all[static_cast<std::size_t>(age)];
    const double e_theta = theta_rad - m.z(m.theta_index(m.delay + age));
    for (int i = 0; i < m.n; ++i) {
      m.z(i) += gain(i, 0) * e_pos + gain(i, 1) * e_vel + gain(i, 2) * e_theta;
    }
  } else {
    for (int i = 0; i < m.n; ++i) m.z(i) += m.gain_drive(i, 0) * e_pos + m.gain_drive(i, 1) * e_vel;
  }
}

State StateEstimator::state() const { return impl_->z.head<4>(); }

double StateEstimator::force_disturbance_n() const { return impl_->z(kForce); }

}  // namespace antisway::control
