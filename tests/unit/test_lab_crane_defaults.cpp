// The start-up warning for model values left at the paper's laboratory crane (Table I: 38 kg
// cart, 10 kg payload, 1.5 m rope, C_c 20 Ns/m, C_p 0.1 Nms/rad; limits ±1000 N, ±1.2 m/s).
#include <gtest/gtest.h>

#include "daemon/config/lab_crane_defaults.hpp"

namespace antisway::config {
namespace {

TEST(LabCraneDefaults, NamesEveryValueOfTheLabCrane) {
  control::CraneParams model;
  model.cart_mass_kg = 38.0;
  model.payload_mass_kg = 10.0;
  model.rope_length_m = 1.5;
  model.cart_viscous_friction_ns_per_m = 20.0;
  model.rope_damping_nms_per_rad = 0.1;
  control::Limits limits;
  limits.force_min_n = -1000.0;
  limits.force_max_n = 1000.0;
  limits.cart_velocity_min_mps = -1.2;
  limits.cart_velocity_max_mps = 1.2;
  const std::vector<std::string> v = lab_crane_values(model, limits);
  ASSERT_EQ(v.size(), 9u);
  EXPECT_EQ(v[0], "model.cart_mass_kg 38");
  EXPECT_EQ(v[2], "model.rope_length_m 1.5");
  EXPECT_EQ(v[5], "limits.force_max_n 1000");
}

TEST(LabCraneDefaults, AMeasuredCraneGetsNoWarning) {
  control::CraneParams model;
  model.cart_mass_kg = 2400.0;
  model.payload_mass_kg = 5000.0;
  model.rope_length_m = 8.0;
  model.cart_viscous_friction_ns_per_m = 300.0;
  model.rope_damping_nms_per_rad = 2.0;
  control::Limits limits;
  limits.force_min_n = -20000.0;
  limits.force_max_n = 20000.0;
  limits.cart_velocity_min_mps = -0.8;
  limits.cart_velocity_max_mps = 0.8;
  EXPECT_TRUE(lab_crane_values(model, limits).empty());
  EXPECT_EQ(lab_crane_warning(model, limits), "");
  model.rope_length_m = 1.5;  // one left at the lab crane's
  EXPECT_EQ(lab_crane_warning(model, limits),
            "model values of the paper's laboratory crane (the defaults): model.rope_length_m 1.5; "
            "enter this crane's own (README, \"Bring-up on a real crane\")");
}

}  // namespace
}  // namespace antisway::config
