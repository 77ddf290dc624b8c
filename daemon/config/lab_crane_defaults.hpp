// Which model and limit values of a configuration are still those of the paper's laboratory crane
// (38 kg cart, 10 kg payload, 1.5 m rope, ±1000 N, ±1.2 m/s): the defaults of `model` and
// `limits`. A real crane running on them is controlled with the wrong pendulum and the wrong
// mass, so the daemon says so at start-up and --check-config warns.
#pragma once

#include <string>
#include <vector>

#include "control/crane_params.hpp"

namespace antisway::config {

// "model.cart_mass_kg 38" for each value equal to the lab crane's, in the file's key order.
std::vector<std::string> lab_crane_values(const control::CraneParams& model,
                                          const control::Limits& limits);

// One line naming them, or empty when none is left at the lab crane's value.
std::string lab_crane_warning(const control::CraneParams& model, const control::Limits& limits);

}  // namespace antisway::config
