#include "daemon/config/lab_crane_defaults.hpp"

#include <sstream>

namespace antisway::config {

std::vector<std::string> lab_crane_values(const control::CraneParams& model,
                                          const control::Limits& limits) {
  // The paper's Table I and limits (10)-(11), written out here rather than taken from the
  // structs' defaults, so that a change of a default does not silently change this list.
  struct Value {
    const char* key;
    double configured;
    double lab_crane;
  };
  const Value values[] = {
      {"model.cart_mass_kg", model.cart_mass_kg, 38.0},
      {"model.payload_mass_kg", model.payload_mass_kg, 10.0},
      {"model.rope_length_m", model.rope_length_m, 1.5},
      {"model.cart_viscous_friction_ns_per_m", model.cart_viscous_friction_ns_per_m, 20.0},
      {"model.rope_damping_nms_per_rad", model.rope_damping_nms_per_rad, 0.1},
      {"limits.force_max_n", limits.force_max_n, 1000.0},
      {"limits.force_min_n", limits.force_min_n, -1000.0},
      {"limits.cart_velocity_max_mps", limits.cart_velocity_max_mps, 1.2},
      {"limits.cart_velocity_min_mps", limits.cart_velocity_min_mps, -1.2},
  };
  std::vector<std::string> out;
  for (const Value& v : values) {
    if (v.configured != v.lab_crane) continue;
    std::ostringstream s;
    s << v.key << " " << v.configured;
    out.push_back(s.str());
  }
  return out;
}

std::string lab_crane_warning(const control::CraneParams& model, const control::Limits& limits) {
  const std::vector<std::string> values = lab_crane_values(model, limits);
  if (values.empty()) return "";
  std::string s = "model values of the paper's laboratory crane (the defaults): ";
  for (std::size_t i = 0; i < values.size(); ++i) s += (i ? ", " : "") + values[i];
  s += "; enter this crane's own (README, \"Bring-up on a real crane\")";
  return s;
}

}  // namespace antisway::config
