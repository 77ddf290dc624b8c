#include "daemon/config/cycle_period.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::config {

double mpc_period_at_cycle(double mpc_period_s, double cycle_s) {
  // 1e-9: 0.024 / 0.002 is 12.000000000000002 in binary floating point.
  const double multiples = std::max(1.0, std::ceil(mpc_period_s / cycle_s - 1e-9));
  return multiples * cycle_s;
}

int delay_steps_at_cycle(int steps, double from_cycle_s, double to_cycle_s) {
  return static_cast<int>(std::lround(static_cast<double>(steps) * from_cycle_s / to_cycle_s));
}

ControllerConfig at_cycle_period(ControllerConfig c, double cycle_s) {
  if (!(cycle_s > 0.0)) {
    throw std::invalid_argument("at_cycle_period: the cycle must be positive, got " +
                                std::to_string(cycle_s) + " s");
  }
  const double from_s = c.scheme.pid.period_s;
  c.estimator.theta_delay_steps =
      delay_steps_at_cycle(c.estimator.theta_delay_steps, from_s, cycle_s);
  c.scheme.mpc.period_s = mpc_period_at_cycle(c.scheme.mpc.period_s, cycle_s);
  c.scheme.pid.period_s = cycle_s;
  // As read_controller_config derives them.
  c.scheme.mpc.substep_period_s = cycle_s;
  c.estimator.period_s = cycle_s;
  return c;
}

}  // namespace antisway::config
