#include "tools/sim/hoist_drive.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::sim {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("HoistDrive: " + what);
}

bool positive(double v) { return v > 0.0 && std::isfinite(v); }

}  // namespace

HoistDrive::HoistDrive(const HoistDriveParams& p) : p_(p) {
  require(positive(p.speed_bandwidth_rad_s), "speed_bandwidth_rad_s must be positive");
  require(p.integral_corner_rad_s >= 0.0 && std::isfinite(p.integral_corner_rad_s),
          "integral_corner_rad_s must be non-negative");
  require(positive(p.tuned_mass_kg), "tuned_mass_kg must be positive");
  require(positive(p.max_speed_mps), "max_speed_mps must be positive");
  require(positive(p.max_accel_mps2), "max_accel_mps2 must be positive");
  require(positive(p.max_force_n), "max_force_n must be positive");
}

void HoistDrive::enable(double holding_force_n) {
  require(std::isfinite(holding_force_n), "enable holding_force_n must be finite");
  if (enabled_) return;
  enabled_ = true;
  ramp_mps_ = 0.0;
  integrator_n_ = std::clamp(holding_force_n, -p_.max_force_n, p_.max_force_n);
}

void HoistDrive::disable() {
  enabled_ = false;
  ramp_mps_ = 0.0;
  integrator_n_ = 0.0;
}

double HoistDrive::update(double speed_reference_mps, double rope_speed_mps, double dt_s) {
  require(std::isfinite(speed_reference_mps) && std::isfinite(rope_speed_mps),
          "update speeds must be finite");
  require(std::isfinite(dt_s) && dt_s >= 0.0, "update dt_s must be non-negative and finite");
  if (!enabled_) return 0.0;
  const double target = std::clamp(speed_reference_mps, -p_.max_speed_mps, p_.max_speed_mps);
  const double max_change = p_.max_accel_mps2 * dt_s;
  ramp_mps_ += std::clamp(target - ramp_mps_, -max_change, max_change);

  const double kp = p_.tuned_mass_kg * p_.speed_bandwidth_rad_s;
  const double ki = kp * p_.integral_corner_rad_s;
  const double error = ramp_mps_ - rope_speed_mps;
  const double unclamped = integrator_n_ - kp * error;
  const double force = std::clamp(unclamped, -p_.max_force_n, p_.max_force_n);
  // The integrator moves by -Ki e: hold it while that would push a clamped output further out.
  const double step = -ki * error * dt_s;
  const bool winding_up =
      (unclamped > p_.max_force_n && step > 0.0) || (unclamped < -p_.max_force_n && step < 0.0);
  if (!winding_up) {
    integrator_n_ = std::clamp(integrator_n_ + step, -p_.max_force_n, p_.max_force_n);
  }
  return force;
}

}  // namespace antisway::sim
