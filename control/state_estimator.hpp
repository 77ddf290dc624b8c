// The loop's state estimate: a steady-state Kalman filter on the discrete model, with the
// inclinometer's delay and the unmodelled force as states.
// Contract: SI units; predict() and correct() once per period on the RT thread; no allocation
// after construction (gains computed there), no I/O, threads or clocks.
#pragma once

#include <memory>

#include "control/crane_model.hpp"
#include "control/crane_params.hpp"

namespace antisway::control {

struct EstimatorConfig {
  CraneParams model;
  double period_s = 0.001;
  double cart_position_noise_m = 1e-4;  // measurement std dev
  double cart_velocity_noise_mps = 5e-3;
  double theta_noise_rad = 2e-3;
  int theta_delay_steps = 0;    // inclinometer delay in estimator periods
  double force_noise_n = 50.0;  // process noise: unmodelled force (friction, disturbance)
  // Extension: the unmodelled force is also estimated as a state d (a random walk entering like the
  // drive force) so that steps such as Coulomb friction reversing are followed without lag in
  // theta_dot. Its intensity: std dev of the change of d over one second, N/sqrt(s). 0 removes d.
  double force_drift_n_per_sqrt_s = 3000.0;
  double theta_accel_noise_rad_s2 = 0.05;  // process noise on theta'' (nonlinearity, damping error)
  // The most periods the inclinometer's reading may be older than an answer to the last SYNC (its
  // answer straddled ticks: the caller tells from its receive stamp); older ones count as this
  // old. Sizes the history.
  int max_theta_age_steps = 2;
};

// Kalman filter on the 1 ms model: measures cart position and velocity (drive) and theta
// (inclinometer, noisy, quantised, delayed); estimates the full state including theta_dot.
// No allocation after construction. The inclinometer delay is handled by augmenting the state with
// the last theta_delay_steps + max_theta_age_steps values of theta; the gains are the steady-state
// Kalman gains (without the inclinometer, and with it for each slope age), computed at
// construction by solving the Riccati equation.
// Construction throws std::invalid_argument naming a bad field.
class StateEstimator {
 public:
  explicit StateEstimator(const EstimatorConfig& config);
  ~StateEstimator();
  void reset(const State& x0);
  // Continue from another filter's estimate (its whole augmented state: the delayed angles and
  // the unmodelled force too), e.g. one built for another rope taking over from this one. Both
  // must have the same theta_delay_steps and the same force state (std::invalid_argument
  // otherwise). No allocation.
  void adopt_state(const StateEstimator& other);
  // Time update with the force applied during the period that just ended.
  void predict(double force_n);
  // Measurement update. theta_rad is the inclinometer reading as received now (it may describe an
  // older state: theta_delay_steps). theta_valid = false skips the inclinometer.
  void correct(double cart_position_m, double cart_velocity_mps, double theta_rad,
               bool theta_valid);
  // The same with an inclinometer reading that answers a SYNC theta_age_periods before the last
  // one (so it is theta_delay_steps + theta_age_periods behind the present; beyond
  // max_theta_age_steps taken as that, negative as 0). The drive's readings answer the last SYNC.
  // No allocation.
  void correct(double cart_position_m, double cart_velocity_mps, double theta_rad, bool theta_valid,
               int theta_age_periods);
  int max_theta_age_steps() const;
  State state() const;
  // Extension: the estimated unmodelled force on the cart (friction, disturbance, mass error), N.
  double force_disturbance_n() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace antisway::control
