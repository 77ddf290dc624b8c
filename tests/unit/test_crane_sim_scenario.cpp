// crane-sim scenario files: config/sim/paper.yaml carries the paper's section V plant, and the
// strict reader reports unknown keys, wrong types and bad values with file:line:key.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "common/config/config_error.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::crane_sim {
namespace {

std::string source(const char* rel) { return std::string(ANTISWAY_SOURCE_DIR) + "/" + rel; }

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = std::string(ANTISWAY_BINARY_DIR) + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// All issues of a file as one string.
std::string issues_of(const std::string& path) {
  try {
    load_sim_scenario(path);
  } catch (const config::ConfigError& e) {
    std::string all;
    for (const auto& i : e.issues()) all += i.to_string() + "\n";
    return all;
  }
  return "";
}

TEST(CraneSimScenario, PaperFileHasTheSectionVPlant) {
  const SimScenario s =
      load_sim_scenario(std::string(ANTISWAY_SOURCE_DIR) + "/config/sim/paper.yaml");
  EXPECT_EQ(s.plant.crane.cart_mass_kg, 49.4);
  EXPECT_EQ(s.plant.crane.payload_mass_kg, 10.0);
  EXPECT_EQ(s.plant.crane.rope_length_m, 1.5);
  EXPECT_EQ(s.plant.crane.cart_viscous_friction_ns_per_m, 10.0);
  EXPECT_EQ(s.plant.coulomb_static_n, 150.0);
  EXPECT_EQ(s.plant.coulomb_sliding_n, 150.0);
  EXPECT_FALSE(s.forward_pressed(0.99));
  EXPECT_TRUE(s.forward_pressed(1.0));
  EXPECT_TRUE(s.forward_pressed(5.99));
  EXPECT_FALSE(s.forward_pressed(6.0));
  EXPECT_FALSE(s.backward_pressed(3.0));
  EXPECT_EQ(s.disturbance_n(8.99), 0.0);
  EXPECT_EQ(s.disturbance_n(9.0), 500.0);
  EXPECT_EQ(s.disturbance_n(100.0), 500.0);
  EXPECT_EQ(s.drive.node, 1);
  EXPECT_EQ(s.inclinometer.node, 2);
  EXPECT_EQ(s.io.node, 3);
  EXPECT_EQ(s.io.external_buttons_cob_id, 0x203u);
  EXPECT_EQ(s.period_s, 0.001);
  EXPECT_TRUE(s.faults.empty());
}

TEST(CraneSimScenario, FaultsAndHexCodes) {
  const std::string path = write_temp("crane_sim_faults.yaml",
                                      "faults:\n"
                                      "  - {at_s: 2.0, node: io, kind: silent, until_s: 3.0}\n"
                                      "  - {at_s: 4.0, node: drive, kind: emcy, code: 0x2310,"
                                      " error_register: 0x02}\n"
                                      "  - {at_s: 5.0, node: inclinometer, kind: frozen}\n");
  const SimScenario s = load_sim_scenario(path);
  ASSERT_EQ(s.faults.size(), 3u);
  EXPECT_EQ(s.faults[0].device, SimDevice::kIo);
  EXPECT_EQ(s.faults[0].kind, FaultKind::kSilent);
  EXPECT_EQ(s.faults[0].until_s, 3.0);
  EXPECT_EQ(s.faults[1].emcy_code, 0x2310);
  EXPECT_EQ(s.faults[1].error_register, 0x02);
  EXPECT_EQ(s.faults[2].kind, FaultKind::kFrozenSensor);
  EXPECT_TRUE(std::isinf(s.faults[2].until_s));
}

TEST(CraneSimScenario, UnknownKeysAndWrongTypesNameFileLineAndKey) {
  const std::string path = write_temp("crane_sim_bad.yaml",
                                      "plant:\n"
                                      "  cart_mass_kg: heavy\n"
                                      "  cart_mas_kg: 3\n"
                                      "nodes: {drive: 1, inclinometer: 1, io: 3}\n"
                                      "inclinometer: {resolution_mdeg: 5}\n"
                                      "faults:\n"
                                      "  - {at_s: 1.0, node: drive, kind: frozen}\n");
  const std::string issues = issues_of(path);
  EXPECT_NE(issues.find(path + ":2:17: plant.cart_mass_kg: expected a number"), std::string::npos)
      << issues;
  EXPECT_NE(issues.find(path + ":3:3: plant.cart_mas_kg: unknown key"), std::string::npos)
      << issues;
  EXPECT_NE(issues.find("nodes.drive: the three node ids must differ"), std::string::npos)
      << issues;
  EXPECT_NE(issues.find(":5:33: inclinometer.resolution_mdeg: must be 1, 10, 100 or 1000"),
            std::string::npos)
      << issues;
  EXPECT_NE(issues.find("faults[0].node: only the inclinometer can freeze"), std::string::npos)
      << issues;
}

TEST(CraneSimScenario, DisconnectedAndOutOfRangeFaults) {
  const std::string path = write_temp("crane_sim_faults2.yaml",
                                      "faults:\n"
                                      "  - {at_s: 4.0, node: drive, kind: disconnected}\n"
                                      "  - {at_s: 1.0, until_s: 2.0, node: inclinometer, "
                                      "kind: out_of_range}\n"
                                      "  - {at_s: 3.0, node: inclinometer, kind: out_of_range, "
                                      "slope_deg: -45.5}\n");
  const SimScenario s = load_sim_scenario(path);
  ASSERT_EQ(s.faults.size(), 3u);
  EXPECT_EQ(s.faults[0].device, SimDevice::kDrive);
  EXPECT_EQ(s.faults[0].kind, FaultKind::kDisconnected);
  EXPECT_TRUE(std::isinf(s.faults[0].until_s));
  EXPECT_EQ(s.faults[1].kind, FaultKind::kOutOfRange);
  EXPECT_EQ(s.faults[1].until_s, 2.0);
  EXPECT_EQ(s.faults[1].slope_deg, 90.0);  // the documented default
  EXPECT_EQ(s.faults[2].slope_deg, -45.5);
  EXPECT_STREQ(to_string(FaultKind::kDisconnected), "disconnected");
  EXPECT_STREQ(to_string(FaultKind::kOutOfRange), "out_of_range");
}

TEST(CraneSimScenario, OutOfRangeOnlyForTheInclinometerAndSlopeOnlyForIt) {
  const std::string path = write_temp("crane_sim_bad_faults.yaml",
                                      "faults:\n"
                                      "  - {at_s: 1.0, node: drive, kind: out_of_range}\n"
                                      "  - {at_s: 1.0, node: io, kind: disconnected, "
                                      "slope_deg: 3}\n"
                                      "  - {at_s: 1.0, node: io, kind: unplugged}\n");
  const std::string issues = issues_of(path);
  EXPECT_NE(issues.find("faults[0].node: only the inclinometer and the hoist can read out of "
                        "range"),
            std::string::npos)
      << issues;
  EXPECT_NE(issues.find("faults[1].slope_deg: unknown key"), std::string::npos) << issues;
  EXPECT_NE(issues.find("faults[2].kind"), std::string::npos) << issues;
}

// The hoist's encoder gone wrong: its position reports rope_length_m, which it must be given.
TEST(CraneSimScenario, OutOfRangeOnTheHoistReportsTheRopeItIsGiven) {
  const SimScenario s = load_sim_scenario(source("config/sim/faults/hoist-rope-implausible.yaml"));
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_EQ(s.faults[0].device, SimDevice::kHoist);
  EXPECT_EQ(s.faults[0].kind, FaultKind::kOutOfRange);
  EXPECT_EQ(s.faults[0].rope_length_m, 9.0);
  EXPECT_EQ(s.faults[0].at_s, 4.0);
  const std::string issues =
      issues_of(write_temp("crane_sim_bad_hoist_fault.yaml",
                           "hoist: {}\n"
                           "faults:\n"
                           "  - {at_s: 1.0, node: hoist, kind: out_of_range}\n"
                           "  - {at_s: 1.0, node: hoist, kind: out_of_range, rope_length_m: -2}\n"
                           "  - {at_s: 1.0, node: inclinometer, kind: out_of_range, "
                           "rope_length_m: 2}\n"));
  EXPECT_NE(issues.find("faults[0].rope_length_m: required for the hoist"), std::string::npos)
      << issues;
  EXPECT_NE(issues.find("faults[1].rope_length_m"), std::string::npos) << issues;
  EXPECT_NE(issues.find("faults[2].rope_length_m: unknown key"), std::string::npos) << issues;
  const SimScenario silent = load_sim_scenario(source("config/sim/faults/hoist-silent.yaml"));
  ASSERT_EQ(silent.faults.size(), 1u);
  EXPECT_EQ(silent.faults[0].kind, FaultKind::kSilent);
  EXPECT_EQ(silent.faults[0].device, SimDevice::kHoist);
}

TEST(CraneSimScenario, MissingFileIsAnError) {
  EXPECT_NE(issues_of("/nonexistent/crane.yaml").find("cannot open the file"), std::string::npos);
}

}  // namespace
}  // namespace antisway::crane_sim
