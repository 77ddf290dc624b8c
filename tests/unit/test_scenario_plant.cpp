// crane-scenario's plant with and without a hoist, against the hoist reference's kinematics
// computed by hand, the suite's "rope still" instant on hand-built rows, and hoist.csv.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tools/scenario/hoist_csv.hpp"
#include "tools/scenario/scenario_plant.hpp"
#include "tools/scenario/suite.hpp"

namespace antisway::scenario {
namespace {

constexpr double kDt = 0.001;

ScenarioConfig lifting_config() {
  ScenarioConfig c;  // the paper's crane (38 kg cart, 10 kg payload) with a hoist from 4 m
  c.plant.crane.rope_length_m = 4.0;
  sim::HoistPlantSettings h;
  h.initial_rope_length_m = 4.0;
  h.min_rope_length_m = 1.0;
  h.max_rope_length_m = 4.0;
  h.drive.max_speed_mps = 0.5;
  h.drive.max_accel_mps2 = 0.5;
  h.drive.tuned_mass_kg = c.plant.crane.payload_mass_kg;
  c.hoist = h;
  c.hoist_buttons = {{/*up=*/true, 0.0, 20.0}};
  return c;
}

TEST(ScenarioPlant, WithoutAHoistTheRopeIsThePlantsAndNeverMoves) {
  ScenarioConfig c;
  c.plant.crane.rope_length_m = 2.5;
  ScenarioPlant plant(c, kDt);
  EXPECT_FALSE(plant.hoisting());
  for (int k = 0; k < 2000; ++k) plant.step(k * kDt, 20.0, 0.0, kDt);
  EXPECT_EQ(plant.rope_length_m(), 2.5);
  EXPECT_EQ(plant.rope_speed_mps(), 0.0);
  EXPECT_GT(plant.state().cart_vel_mps, 0.1) << "the cart moved under 20 N";
}

// Holding "up" from 4 m: the reference ramps at 0.5 m/s^2 to 0.5 m/s in 1 s (0.25 m), cruises, and
// brakes at 0.9 x 0.5 m/s^2 on its soft limit at 1 m (0.5^2 / 0.9 = 0.2778 m in 1.111 s): 2.4722 m
// of cruise take 4.944 s, so the reference of a rope that followed it exactly would stand at
// 7.056 s. The drive's speed loop (20 rad/s, PI) follows 50 ms behind, about 2.5 cm of rope at
// full speed, and overshoots its ramp by a few per cent; the braking curve runs on the measured
// rope, so the reference stands within about one such lag of 7.056 s (7.006 s measured).
TEST(ScenarioPlant, TheHoistLiftsOnItsButtonAndStopsAtTheSoftLimit) {
  const ScenarioConfig c = lifting_config();
  ScenarioPlant plant(c, kDt);
  ASSERT_TRUE(plant.hoisting());
  EXPECT_EQ(plant.rope_length_m(), 4.0);
  double peak_up_mps = 0.0, at_1s = 0.0, at_4s = 0.0, reference_still_s = -1.0;
  for (int k = 0; k < 10000; ++k) {
    const double t = k * kDt;
    plant.step(t, 0.0, 0.0, kDt);
    peak_up_mps = std::max(peak_up_mps, -plant.rope_speed_mps());
    if (k == 999) at_1s = plant.rope_length_m();
    if (k == 3999) at_4s = plant.rope_length_m();
    if (reference_still_s < 0.0 && t > 2.0 && plant.hoist_reference_mps() == 0.0) {
      reference_still_s = t;
    }
  }
  EXPECT_NEAR(at_1s, 4.0 - 0.25, 0.03);
  EXPECT_NEAR(at_4s, 4.0 - 0.25 - 0.5 * 3.0, 0.03);
  EXPECT_NEAR(peak_up_mps, 0.5, 0.03);  // 0.518 measured
  EXPECT_NEAR(reference_still_s, 7.056, 0.06);
  EXPECT_NEAR(plant.rope_length_m(), 1.0, 0.01) << "stopped at the soft limit";
  EXPECT_GE(plant.rope_length_m(), 1.0 - 0.01);
  EXPECT_NEAR(plant.rope_speed_mps(), 0.0, 1e-3);
}

TEST(ScenarioPlant, TheReferenceIsTheDaemonsWithTheEndStopsAsSoftLimits) {
  const control::HoistReferenceConfig r = scenario_hoist_reference(*lifting_config().hoist, kDt);
  EXPECT_EQ(r.rope_length_min_m, 1.0);
  EXPECT_EQ(r.rope_length_max_m, 4.0);
  EXPECT_EQ(r.speed_max_mps, 0.5);
  EXPECT_EQ(r.acceleration_max_mps2, 0.5);
  EXPECT_EQ(r.period_s, kDt);
}

// Rows one second apart with the hoist reference given (the rope's own speed wobbling beside it).
RunResult rows(const std::vector<double>& references_mps) {
  RunResult r;
  for (std::size_t k = 0; k < references_mps.size(); ++k) {
    ctl::TraceRow t;
    t.t_s = static_cast<double>(k);
    r.trace.push_back(t);
    r.hoist.push_back(HoistRow{1.0, 0.004 * ((k % 2) ? 1.0 : -1.0), references_mps[k]});
  }
  return r;
}

// The rope is still kRopeSettleS (0.15 s) after its reference stopped for good: the start of the
// final stretch below 1 mm/s. The drive's own wobble under a swinging load (4 mm/s here) does
// not count.
TEST(SuiteRopeStill, TheReferencesFinalStopAndTheDrivesSettlingTime) {
  EXPECT_DOUBLE_EQ(rope_still_s(rows({0.0, 0.5, -0.5, 0.0009, 0.0, 0.0})), 3.15);
  EXPECT_DOUBLE_EQ(rope_still_s(rows({0.0, 0.5, 0.001, 0.0, 0.0})), 3.15) << "1 mm/s still moves";
  EXPECT_TRUE(std::isnan(rope_still_s(rows({0.0, 0.0, 0.0})))) << "never moved";
  EXPECT_TRUE(std::isnan(rope_still_s(rows({0.0, 0.0, 0.3})))) << "moving at the end";
  EXPECT_TRUE(std::isnan(rope_still_s(RunResult{}))) << "no hoist";
}

// hoist.csv: one row per hoist row at its trace row's time (antiswayd-sim's trace may be cut at
// the run's end, so never more rows than the trace), nothing at all without a hoist.
TEST(HoistCsv, OneRowPerHoistRowAtTheTracesTimes) {
  const std::string dir = ::testing::TempDir() + "hoist_csv_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<ctl::TraceRow> trace(2);
  trace[0].t_s = 0.5;
  trace[1].t_s = 0.501;
  write_hoist_csv(dir, trace, {});
  EXPECT_FALSE(std::filesystem::exists(dir + "/hoist.csv"));
  write_hoist_csv(dir, trace,
                  {HoistRow{1.5, 0.25, 0.5}, HoistRow{1.75, -0.125, 0.0}, HoistRow{2.0, 0.0, 0.0}});
  std::ifstream in(dir + "/hoist.csv");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(),
            "t,rope_length_m,rope_speed_mps,hoist_reference_mps\n"
            "0.500000,1.5,0.25,0.5\n"
            "0.501000,1.75,-0.125,0\n");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace antisway::scenario
