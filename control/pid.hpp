// The velocity loop: a discrete ISA-form PID with derivative filter, saturation and
// back-calculation anti-windup that counts the feedforward.
// Contract: N and m/s; update() once per PID period on the RT thread; no allocation, I/O, threads
// or clocks (the period is configured, not measured).
#pragma once

namespace antisway::control {

struct PidConfig {
  double period_s = 0.001;
  double kp = 1800.0;    // N per (m/s)
  double ti_s = 0.2778;  // integral time; <= 0 or inf disables the integral
  double td_s = 0.0056;  // derivative time
  double derivative_filter_n = 20.0;
  double output_min = -1000.0;  // saturation of feedforward + PID (N)
  double output_max = 1000.0;
  bool derivative_on_measurement = false;  // the paper: derivative on the error
  // Back-calculation anti-windup tracking time. <= 0 picks Astrom's rule sqrt(Ti*Td), or Ti when
  // Td == 0; the value used is never below period_s (see tracking_time_s()).
  double tracking_time_s = 0.0;
};

// Discrete ISA-form PID, u = Kp (e + 1/Ti * integral(e) + Td * s/(1 + s Td/N) e) + feedforward,
// saturated to [output_min, output_max], with anti-windup that counts the feedforward in the
// saturation. No allocation, no I/O.
//
// Discretisation (period Ts):
//   P[k] = Kp e[k]
//   D[k] = Td/(Td + N Ts) D[k-1] + Kp Td N/(Td + N Ts) (e[k] - e[k-1])   (backward Euler; the pole
//          Td/(Td + N Ts) lies in [0, 1) for any Td/N, so the filter never oscillates or diverges;
//          with derivative_on_measurement, -(y[k] - y[k-1]) replaces e[k] - e[k-1])
//   v[k] = feedforward[k] + P[k] + I[k] + D[k],  u[k] = clamp(v[k], output_min, output_max)
//   I[k+1] = I[k] + Kp Ts/Ti e[k] + Ts/Tt (u[k] - v[k])   (forward Euler with back-calculation)
// The integral is forward Euler: I[k] holds the errors up to k-1, so the integrator update can see
// the saturated output u[k] (which includes the feedforward) and bleed off exactly the excess.
// Under a lasting saturation the integrator settles where Kp Ts/Ti e = Ts/Tt (v - u), i.e. the
// unsaturated output exceeds the limit by only Tt Kp e / Ti.
// With the integral disabled, I is a constant bias set by reset() (classical manual reset).
class Pid {
 public:
  explicit Pid(const PidConfig& config);  // throws std::invalid_argument on bad parameters

  // Bumpless start: the first update after reset produces `current_output_n` (as far as the
  // saturation allows) for the given setpoint/measurement, with no derivative kick.
  void reset(double setpoint, double measured, double current_output_n = 0.0,
             double feedforward_n = 0.0);

  // One period: returns the saturated total output (feedforward included).
  // A non-finite argument leaves the state untouched, returns the previous output and sets
  // last_update_rejected(). Without a prior reset() the first update starts with I = 0 and no
  // derivative kick.
  double update(double setpoint, double measured, double feedforward_n = 0.0);

  // The terms of the last output (after reset(): the ones the first update will use if nothing
  // changes).
  double proportional() const { return p_; }
  double integral() const { return i_; }
  double derivative() const { return d_; }
  bool saturated() const { return saturated_; }
  bool last_update_rejected() const { return rejected_; }
  double tracking_time_s() const { return tracking_time_s_; }
  const PidConfig& config() const { return config_; }

 private:
  PidConfig config_;
  bool integral_enabled_ = false;
  double integral_gain_ = 0.0;  // Kp Ts / Ti
  double tracking_gain_ = 0.0;  // Ts / Tt
  double tracking_time_s_ = 0.0;
  double derivative_pole_ = 0.0;        // Td / (Td + N Ts)
  double derivative_gain_ = 0.0;        // Kp Td N / (Td + N Ts)
  double p_ = 0.0, i_ = 0.0, d_ = 0.0;  // the terms of the last output
  double integrator_ = 0.0;             // I for the next update
  double prev_error_ = 0.0, prev_measured_ = 0.0;
  double last_output_ = 0.0;
  bool started_ = false;
  bool saturated_ = false;
  bool rejected_ = false;
};

}  // namespace antisway::control
