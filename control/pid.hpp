#pragma once
// CONTRACT (written before the implementation; the implementer may extend, not break, it).

namespace antisway::control {

struct PidConfig {
  double period_s = 0.001;
  double kp = 1800.0;            // N per (m/s)
  double ti_s = 0.2778;          // integral time; <= 0 or inf disables the integral
  double td_s = 0.0056;          // derivative time
  double derivative_filter_n = 20.0;
  double output_min = -1000.0;   // saturation of feedforward + PID (N)
  double output_max = 1000.0;
  bool derivative_on_measurement = false;  // the paper: derivative on the error
};

// Discrete ISA-form PID, u = Kp (e + 1/Ti * integral(e) + Td * s/(1 + s Td/N) e) + feedforward,
// saturated to [output_min, output_max], with anti-windup that counts the feedforward in the
// saturation. No allocation, no I/O.
class Pid {
 public:
  explicit Pid(const PidConfig& config);  // throws std::invalid_argument on bad parameters

  // Bumpless start: the first update after reset produces `current_output_n` (as far as the
  // saturation allows) for the given setpoint/measurement, with no derivative kick.
  void reset(double setpoint, double measured, double current_output_n = 0.0, double feedforward_n = 0.0);

  // One period: returns the saturated total output (feedforward included).
  double update(double setpoint, double measured, double feedforward_n = 0.0);

  double proportional() const { return p_; }
  double integral() const { return i_; }
  double derivative() const { return d_; }
  bool saturated() const { return saturated_; }
  const PidConfig& config() const { return config_; }

 private:
  PidConfig config_;
  double p_ = 0.0, i_ = 0.0, d_ = 0.0;
  double prev_error_ = 0.0, prev_measured_ = 0.0;
  bool started_ = false;
  bool saturated_ = false;
  double pending_bumpless_output_ = 0.0;
};

}  // namespace antisway::control
