#include "tools/sim/crane_with_hoist.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace antisway::sim {

CraneWithHoist::CraneWithHoist(const HoistingPlantParams& plant, const HoistDriveParams& drive,
                               double drive_loop_period_s)
    : plant_(plant), drive_(drive), loop_period_s_(drive_loop_period_s) {
  if (!(drive_loop_period_s > 0.0 && std::isfinite(drive_loop_period_s))) {
    throw std::invalid_argument("CraneWithHoist: drive_loop_period_s must be positive");
  }
}

void CraneWithHoist::reset(const HoistingState& s) {
  HoistingState held = s;
  held.rope_speed_mps = 0.0;
  held.brake_closed = true;
  plant_.reset(held);
  drive_.disable();
}

void CraneWithHoist::set_hoist_enabled(bool on, double cart_force_n) {
  if (on == drive_.enabled()) return;
  if (on) {
    drive_.enable(plant_.holding_force_n(cart_force_n));
    plant_.open_brake();
  } else {
    drive_.disable();
    plant_.close_brake();
  }
}

double CraneWithHoist::step(double cart_force_n, double disturbance_n,
                            double hoist_speed_reference_mps, double dt_s) {
  if (!(dt_s >= 0.0 && std::isfinite(dt_s))) {
    throw std::invalid_argument("CraneWithHoist: step dt_s must be non-negative and finite");
  }
  if (dt_s == 0.0) return 0.0;
  // The same even split as the plant's sub-steps.
  const int loops = std::max(1, static_cast<int>(std::ceil(dt_s / loop_period_s_ * (1.0 - 1e-12))));
  const double h = dt_s / loops;
  double force_n = 0.0;
  for (int k = 0; k < loops; ++k) {
    force_n = drive_.update(hoist_speed_reference_mps, plant_.state().rope_speed_mps, h);
    plant_.step(cart_force_n, disturbance_n, force_n, h);
  }
  return force_n;
}

}  // namespace antisway::sim
