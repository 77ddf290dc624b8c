// controller.tuning: auto against values computed by hand from the rule's formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "control/auto_tuning.hpp"

namespace antisway::control {
namespace {

AutoTuningInput paper_input() {
  AutoTuningInput in;  // CraneParams and Limits default to Table I and (10)-(11)
  in.reference_speed_mps = 1.0;
  in.pid_period_s = 0.001;
  in.mpc_period_s = 0.024;
  return in;
}

TEST(AutoTuning, PaperCrane) {
  const AutoTuning t = auto_tune(paper_input());
  // wc = 0.0375 / 1 ms = 37.5 rad/s; kp = (38 + 10) kg * 37.5 rad/s = 1800 N/(m/s) (the paper's).
  EXPECT_NEAR(t.kp, 1800.0, 1e-9);
  EXPECT_NEAR(t.ti_s, 10.0 / 37.5, 1e-12);  // 0.2667 s (paper 0.2778)
  // antisway: wc = min(10 sqrt(9.81 / 1.5), 1000 / (48 * 0.1 * 1), 0.05 * 2 pi / 1 ms)
  //    = min(25.5734, 208.33, 314.16) = 25.5734 rad/s (the sway mode binds);
  // kp = 48 kg * 25.5734 rad/s = 1227.52 N/(m/s); ti = 10 / wc = 0.39103 s.
  EXPECT_NEAR(t.antisway_bandwidth_rad_s, 25.5734, 1e-4);
  EXPECT_NEAR(t.antisway_kp, 1227.524, 1e-3);
  EXPECT_NEAR(t.antisway_ti_s, 0.391031, 1e-6);
  EXPECT_EQ(t.td_s, 0.0);  // a PI loop (paper: 5.6 ms; see AutoTuningRule::td_wc)
  EXPECT_EQ(t.derivative_filter_n, 20.0);
  // T_n = 2 pi sqrt(1.5 / 9.81) = 2.45692 s = 102.37 MPC periods -> 103; N_C = round(20.6) = 21.
  EXPECT_EQ(t.prediction_horizon, 103);
  EXPECT_EQ(t.control_horizon, 21);
  // lambda_1 = 1.5^2 / 225 = 0.01 m^2; lambda_u = 1.5 (1 / 1000)^2 = 1.5e-6 (config/tuned.yaml's).
  EXPECT_NEAR(t.weight_sway_rate, 0.01, 1e-15);
  EXPECT_NEAR(t.weight_force, 1.5e-6, 1e-18);
  EXPECT_NEAR(t.force_noise_n, 50.0, 1e-12);
  EXPECT_NEAR(t.force_drift_n_per_sqrt_s, 3000.0, 1e-9);
}

TEST(AutoTuning, TenTimesTheMassesAndForcesScaleGainsAndForceTermsNotTheShape) {
  AutoTuningInput in = paper_input();
  in.model.cart_mass_kg *= 10.0;
  in.model.payload_mass_kg *= 10.0;
  in.model.cart_viscous_friction_ns_per_m *= 10.0;
  in.limits.force_max_n *= 10.0;
  in.limits.force_min_n *= 10.0;
  const AutoTuning t = auto_tune(in);
  EXPECT_NEAR(t.kp, 18000.0, 1e-8);
  EXPECT_NEAR(t.ti_s, 10.0 / 37.5, 1e-12);
  EXPECT_NEAR(t.antisway_kp, 12275.24, 1e-2);  // 10 x the paper crane's: wc is unchanged
  EXPECT_NEAR(t.antisway_ti_s, 0.391031, 1e-6);
  EXPECT_EQ(t.td_s, 0.0);
  EXPECT_EQ(t.prediction_horizon, 103);
  EXPECT_EQ(t.control_horizon, 21);
  EXPECT_NEAR(t.weight_sway_rate, 0.01, 1e-15);
  EXPECT_NEAR(t.weight_force, 1.5e-8, 1e-20);
  // The dimensionless forms: lambda_u (F_max / alpha)^2 and lambda_1 / l^2 are unchanged.
  EXPECT_NEAR(t.weight_force * 10000.0 * 10000.0, 1.5, 1e-12);
  EXPECT_NEAR(t.weight_sway_rate / (1.5 * 1.5), 1.0 / 225.0, 1e-15);
  EXPECT_NEAR(t.force_noise_n, 500.0, 1e-10);
  EXPECT_NEAR(t.force_drift_n_per_sqrt_s, 30000.0, 1e-8);
}

TEST(AutoTuning, WorkshopCrane) {
  AutoTuningInput in = paper_input();
  in.model.cart_mass_kg = 300.0;
  in.model.payload_mass_kg = 1000.0;
  in.model.rope_length_m = 3.0;
  in.limits = Limits{-2000.0, 2000.0, -0.6, 0.6};
  in.reference_speed_mps = 0.5;
  const AutoTuning t = auto_tune(in);
  EXPECT_NEAR(t.kp, 1300.0 * 37.5, 1e-8);  // 48750 N/(m/s)
  // antisway: wc = min(10 sqrt(9.81 / 3), 2000 / (1300 * 0.1 * 0.5), 314.16)
  //    = min(18.0831, 30.769, 314.16) = 18.0831 rad/s; kp = 1300 kg * 18.0831 = 23508.1 N/(m/s).
  EXPECT_NEAR(t.antisway_kp, 23508.1, 0.1);
  // T_n = 2 pi sqrt(3 / 9.81) = 3.47461 s = 144.78 periods -> 145; N_C = round(29.0) = 29.
  EXPECT_EQ(t.prediction_horizon, 145);
  EXPECT_EQ(t.control_horizon, 29);
  EXPECT_NEAR(t.weight_sway_rate, 9.0 / 225.0, 1e-15);
  EXPECT_NEAR(t.weight_force, 1.5 * 0.25 / 4.0e6, 1e-20);  // 9.375e-8
  EXPECT_NEAR(t.force_noise_n, 100.0, 1e-12);
}

TEST(AutoTuning, LongRopeCapsTheControlHorizon) {
  AutoTuningInput in = paper_input();
  in.model.rope_length_m = 12.0;  // T_n = 6.94922 s = 289.55 periods
  const AutoTuning t = auto_tune(in);
  EXPECT_EQ(t.prediction_horizon, 290);
  EXPECT_EQ(t.control_horizon, 32);  // round(58) capped at kMaxControlHorizon
}

TEST(AutoTuning, WithAHoistTheHorizonCoversTheLongestRopeOnly) {
  AutoTuningInput in = paper_input();
  const AutoTuning fixed = auto_tune(in);
  in.longest_rope_m = 10.0;  // T_n = 2 pi sqrt(10 / 9.81) = 6.34386 s = 264.33 periods
  const AutoTuning hoisted = auto_tune(in);
  EXPECT_EQ(hoisted.prediction_horizon, 265);
  EXPECT_EQ(hoisted.control_horizon, 32);  // round(53) capped
  // Everything else stays on the model's 1.5 m rope.
  EXPECT_EQ(hoisted.weight_sway_rate, fixed.weight_sway_rate);
  EXPECT_EQ(hoisted.antisway_bandwidth_rad_s, fixed.antisway_bandwidth_rad_s);
  EXPECT_EQ(hoisted.kp, fixed.kp);
  // A hoist whose longest rope is shorter than the model's keeps the model's horizon.
  in.longest_rope_m = 1.0;
  EXPECT_EQ(auto_tune(in).prediction_horizon, 103);
}

TEST(AutoTuning, AWeakDriveOrASlowLoopBoundTheAntiswayBandwidth) {
  // 10 t crane, 3 m rope: wc = min(18.0831, 20000 / (12500 * 0.1 * 1) = 16, 314.16) = 16 rad/s.
  AutoTuningInput in = paper_input();
  in.model.cart_mass_kg = 2500.0;
  in.model.payload_mass_kg = 10000.0;
  in.model.rope_length_m = 3.0;
  in.limits = Limits{-20000.0, 20000.0, -1.2, 1.2};
  EXPECT_NEAR(auto_tune(in).antisway_kp, 12500.0 * 16.0, 1e-6);
  // The paper's crane with a 100 ms PID period: wc = 0.05 * 2 pi / 0.1 s = 3.14159 rad/s.
  in = paper_input();
  in.pid_period_s = 0.1;
  in.mpc_period_s = 0.1;
  EXPECT_NEAR(auto_tune(in).antisway_kp, 48.0 * std::numbers::pi, 1e-9);  // 150.80 N/(m/s)
}

TEST(AutoTuning, ExactWholePeriodsAreNotRoundedUp) {
  AutoTuningInput in = paper_input();
  const double period = 2.4;  // exactly 100 MPC periods
  in.model.rope_length_m = in.model.gravity_mps2 * std::pow(period / (2.0 * std::numbers::pi), 2);
  EXPECT_EQ(auto_tune(in).prediction_horizon, 100);
}

TEST(AutoTuning, AsymmetricForceLimitsUseTheSmallerMagnitude) {
  AutoTuningInput in = paper_input();
  in.limits.force_min_n = -500.0;
  const AutoTuning t = auto_tune(in);
  EXPECT_NEAR(t.weight_force, 1.5 / 250000.0, 1e-18);
  EXPECT_NEAR(t.force_noise_n, 25.0, 1e-12);
}

TEST(AutoTuning, RejectsImpossibleInputs) {
  AutoTuningInput in = paper_input();
  in.model.payload_mass_kg = -1.0;
  EXPECT_THROW(auto_tune(in), std::invalid_argument);
  in = paper_input();
  in.mpc_period_s = 0.0;
  EXPECT_THROW(auto_tune(in), std::invalid_argument);
  in = paper_input();
  in.limits.force_min_n = 10.0;  // no braking force
  EXPECT_THROW(auto_tune(in), std::invalid_argument);
  in = paper_input();
  in.model.rope_length_m = std::nan("");
  EXPECT_THROW(auto_tune(in), std::invalid_argument);
}

}  // namespace
}  // namespace antisway::control
