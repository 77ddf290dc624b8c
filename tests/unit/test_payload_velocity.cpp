// control::payload_velocity_mps against the pendulum's kinematics: the payload hangs at
// p = x + l sin(theta), so p' = x' + l cos(theta) theta'. Checked at hand-computed points and
// against a central difference of p(t) along a closed-form motion (independent of the formula).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "control/payload_velocity.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::control {
namespace {

TEST(PayloadVelocity, HandComputedPoints) {
  // Hanging straight down: the payload moves with the cart.
  EXPECT_DOUBLE_EQ(payload_velocity_mps(0.7, 2.0, 0.0, 0.0), 0.7);
  // theta = 60 deg (cos 0.5), l = 2 m, theta' = 0.4 rad/s: 0.5 + 2 * 0.5 * 0.4 = 0.9 m/s.
  EXPECT_NEAR(payload_velocity_mps(0.5, 2.0, std::numbers::pi / 3.0, 0.4), 0.9, 1e-15);
  // Rope horizontal (theta = 90 deg): the swing moves the payload vertically only.
  EXPECT_NEAR(payload_velocity_mps(-0.3, 1.5, std::numbers::pi / 2.0, 2.0), -0.3, 1e-15);
  // Small angle: x' + l theta', the linear model's output.
  EXPECT_NEAR(payload_velocity_mps(1.0, 1.5, 1e-6, 0.2), 1.0 + 1.5 * 0.2, 1e-12);
}

TEST(PayloadVelocity, IsTheDerivativeOfThePayloadPosition) {
  // x(t) = 0.3 t^2, theta(t) = 0.4 sin(2.1 t), l = 1.7 m.
  const double l = 1.7;
  auto x = [](double t) { return 0.3 * t * t; };
  auto th = [](double t) { return 0.4 * std::sin(2.1 * t); };
  auto p = [&](double t) { return x(t) + l * std::sin(th(t)); };
  const double h = 1e-5;
  for (double t = 0.0; t < 3.0; t += 0.37) {
    const double v = 0.6 * t;
    const double thd = 0.4 * 2.1 * std::cos(2.1 * t);
    const double numeric = (p(t + h) - p(t - h)) / (2 * h);
    EXPECT_NEAR(payload_velocity_mps(v, l, th(t), thd), numeric, 1e-8) << "t = " << t;
  }
}

TEST(PayloadVelocity, TheSimulatedPlantReportsIt) {
  sim::PlantParams p;
  p.crane.rope_length_m = 2.0;
  sim::NonlinearCrane plant(p);
  sim::PlantState s;
  s.cart_vel_mps = 0.5;
  s.theta_rad = std::numbers::pi / 3.0;
  s.theta_dot_rad_s = 0.4;
  s.stuck = false;
  plant.reset(s);
  EXPECT_NEAR(plant.payload_velocity_mps(), 0.9, 1e-15);
}

}  // namespace
}  // namespace antisway::control
