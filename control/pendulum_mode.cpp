#include "control/pendulum_mode.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::control {
namespace {

void require_positive(double value, const char* field) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(std::string("CraneParams.") + field +
                                " must be finite and > 0, got " + std::to_string(value));
  }
}

}  // namespace

PendulumMode pendulum_mode(const CraneParams& params) {
  require_positive(params.rope_length_m, "rope_length_m");
  require_positive(params.payload_mass_kg, "payload_mass_kg");
  require_positive(params.gravity_mps2, "gravity_mps2");
  const double cp = params.rope_damping_nms_per_rad;
  if (!std::isfinite(cp) || cp < 0.0) {
    throw std::invalid_argument(
        "CraneParams.rope_damping_nms_per_rad must be finite and >= 0, got " + std::to_string(cp));
  }
  const double l = params.rope_length_m;
  PendulumMode mode;
  mode.natural_frequency_rad_s = std::sqrt(params.gravity_mps2 / l);
  mode.damping_ratio = cp / (2.0 * params.payload_mass_kg * l * l * mode.natural_frequency_rad_s);
  return mode;
}

}  // namespace antisway::control
