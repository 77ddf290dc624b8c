// One reader, one set of limits: crane-scenario's scenario files and crane-sim's world files
// share their plant, sensor-channel and timeline sections (tools/sim/world_reader.hpp), so a
// value one tool takes the other takes too, and each refuses the same value naming the same key.
// The limits checked are the ones the two readers used to disagree on (delay_samples 10000 vs
// 100000, max_substep_s (0, inf) vs [1e-7, 1e-3]) and the timeline's required keys.

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <string>

#include "common/config/config_error.hpp"
#include "tools/crane_sim/sim_scenario.hpp"
#include "tools/scenario/scenario_config.hpp"

namespace antisway {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = std::string(ANTISWAY_BINARY_DIR) + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// The issues of loading `text` with `load`, one per line ("" when it loads).
std::string issues(const std::string& name, const std::string& text,
                   const std::function<void(const std::string&)>& load) {
  try {
    load(write_temp(name, text));
  } catch (const config::ConfigError& e) {
    std::string all;
    for (const auto& i : e.issues()) all += i.to_string() + "\n";
    return all;
  }
  return "";
}

std::string scenario_issues(const std::string& text) {
  return issues("world_reader_scenario.yaml", text,
                [](const std::string& p) { scenario::load_scenario_file(p); });
}

std::string sim_issues(const std::string& text) {
  return issues("world_reader_sim.yaml", text,
                [](const std::string& p) { crane_sim::load_sim_scenario(p); });
}

struct Case {
  const char* yaml;
  const char* key;  // the dotted key the issue must name; nullptr: both files load
};

// Each case is valid YAML for both files' layouts (plant, sensors, scenario sections).
const Case kCases[] = {
    {"sensors:\n  theta: {delay_samples: 10000}\n", nullptr},
    {"sensors:\n  theta: {delay_samples: 10001}\n", "sensors.theta.delay_samples"},
    {"sensors:\n  cart_velocity: {delay_samples: -1}\n", "sensors.cart_velocity.delay_samples"},
    {"sensors:\n  cart_position: {noise_std: -0.1}\n", "sensors.cart_position.noise_std"},
    {"plant:\n  max_substep_s: 0.001\n", nullptr},
    {"plant:\n  max_substep_s: 1.0e-7\n", nullptr},
    {"plant:\n  max_substep_s: 0.002\n", "plant.max_substep_s"},
    {"plant:\n  max_substep_s: 1.0e-8\n", "plant.max_substep_s"},
    {"plant:\n  stick_velocity_mps: 0.001\n", nullptr},
    {"plant:\n  stick_velocity_mps: 0\n", "plant.stick_velocity_mps"},
    {"plant:\n  coulomb_static_n: 100\n  coulomb_sliding_n: 120\n", "plant.coulomb_sliding_n"},
    {"scenario:\n  buttons: [{direction: backward, press_s: 2, release_s: 3}]\n", nullptr},
    {"scenario:\n  buttons: [{press_s: 2, release_s: 3}]\n", "scenario.buttons[0].direction"},
    {"scenario:\n  buttons: [{direction: forward, release_s: 3}]\n", "scenario.buttons[0].press_s"},
    {"scenario:\n  buttons: [{direction: forward, press_s: 3, release_s: 3}]\n",
     "scenario.buttons[0].release_s"},
    {"scenario:\n  disturbances: [{start_s: 2, force_n: 10}]\n", nullptr},
    {"scenario:\n  disturbances: [{start_s: 2}]\n", "scenario.disturbances[0].force_n"},
    {"scenario:\n  disturbances: [{start_s: 2, end_s: 1, force_n: 10}]\n",
     "scenario.disturbances[0].end_s"},
    {"scenario:\n  duration_s: 8\n", nullptr},
    {"scenario:\n  duration_s: 0\n", "scenario.duration_s"},
};

TEST(WorldReader, BothFileKindsAcceptAndRefuseAtTheSameLimitsNamingTheKey) {
  for (const Case& c : kCases) {
    const std::string s = scenario_issues(c.yaml);
    const std::string m = sim_issues(c.yaml);
    if (c.key == nullptr) {
      EXPECT_EQ(s, "") << c.yaml;
      EXPECT_EQ(m, "") << c.yaml;
    } else {
      EXPECT_NE(s.find(c.key), std::string::npos) << c.yaml << "crane-scenario said:\n" << s;
      EXPECT_NE(m.find(c.key), std::string::npos) << c.yaml << "crane-sim said:\n" << m;
    }
  }
}

TEST(WorldReader, BothFileKindsReadTheSameTimeline) {
  const char* yaml =
      "scenario:\n"
      "  buttons: [{direction: backward, press_s: 2, release_s: 3.5}]\n"
      "  disturbances: [{start_s: 4, end_s: 5, force_n: -20}]\n"
      "  duration_s: 7.5\n";
  const scenario::ScenarioFile f =
      scenario::load_scenario_file(write_temp("world_reader_timeline_scenario.yaml", yaml));
  const crane_sim::SimScenario s =
      crane_sim::load_sim_scenario(write_temp("world_reader_timeline_sim.yaml", yaml));
  for (const sim::Timeline* t :
       {static_cast<const sim::Timeline*>(&f.scenario), static_cast<const sim::Timeline*>(&s)}) {
    ASSERT_EQ(t->buttons.size(), 1u);
    EXPECT_FALSE(t->forward_pressed(2.5));
    EXPECT_TRUE(t->backward_pressed(2.0));  // [press, release)
    EXPECT_FALSE(t->backward_pressed(3.5));
    EXPECT_EQ(t->disturbance_n(4.0), -20.0);
    EXPECT_EQ(t->disturbance_n(5.0), 0.0);
    EXPECT_EQ(t->duration_s, 7.5);
  }
}

// The hoist's presses ({axis: hoist}) on their own list: crane-sim reads them; crane-scenario
// refuses them by name when its plant has no hoist instead of running without them. A hoist
// direction on the travel (or the other way round) is an error naming the key.
TEST(WorldReader, HoistPressesAreTheirOwnListAndNeedAHoistedPlant) {
  const char* yaml =
      "scenario:\n"
      "  buttons: [{direction: forward, press_s: 1, release_s: 4},\n"
      "            {axis: hoist, direction: up, press_s: 2, release_s: 3},\n"
      "            {axis: hoist, direction: down, press_s: 5, release_s: 6}]\n";
  const crane_sim::SimScenario s =
      crane_sim::load_sim_scenario(write_temp("world_reader_hoist_sim.yaml", yaml));
  ASSERT_EQ(s.buttons.size(), 1u);
  ASSERT_EQ(s.hoist_buttons.size(), 2u);
  EXPECT_TRUE(s.forward_pressed(2.5));
  EXPECT_TRUE(s.hoist_up_pressed(2.0));
  EXPECT_FALSE(s.hoist_up_pressed(3.0));
  EXPECT_FALSE(s.hoist_down_pressed(2.5));
  EXPECT_TRUE(s.hoist_down_pressed(5.5));
  EXPECT_NE(scenario_issues(yaml).find("scenario.buttons"), std::string::npos);
  EXPECT_NE(scenario_issues(yaml).find("the plant has no hoist"), std::string::npos);
  const std::string hoisted = std::string(yaml) + "plant:\n  rope_length_m: 2.0\n  hoist: {}\n";
  EXPECT_EQ(scenario_issues(hoisted.c_str()), "") << scenario_issues(hoisted.c_str());
  const char* wrong =
      "scenario:\n  buttons: [{axis: hoist, direction: forward, press_s: 1, release_s: 2}]\n";
  EXPECT_NE(sim_issues(wrong).find("scenario.buttons[0].direction"), std::string::npos)
      << sim_issues(wrong);
  const char* wrong_axis =
      "scenario:\n  buttons: [{axis: trolley, direction: forward, press_s: 1, release_s: 2}]\n";
  EXPECT_NE(sim_issues(wrong_axis).find("scenario.buttons[0].axis"), std::string::npos)
      << sim_issues(wrong_axis);
}

// crane-scenario's plant.hoist: the keys crane-sim's hoist section has for the physical hoist,
// read by the same reader (hoist_plant.hpp), the initial rope the plant's rope_length_m unless
// given; an error names plant.hoist.<key>, and crane-sim's bus keys are unknown there.
TEST(WorldReader, CraneScenarioPlantHoistSharesCraneSimsPhysicalKeys) {
  const scenario::ScenarioFile f = scenario::load_scenario_file(write_temp(
      "world_reader_plant_hoist.yaml",
      "plant:\n  rope_length_m: 3.0\n  hoist: {min_rope_length_m: 1.0, max_rope_length_m: 4.0,\n"
      "    max_speed_mps: 0.4, max_force_n: 30000, drum_mass_kg: 20}\n"));
  ASSERT_TRUE(f.scenario.hoist.has_value());
  EXPECT_EQ(f.scenario.hoist->initial_rope_length_m, 3.0);
  EXPECT_EQ(f.scenario.hoist->min_rope_length_m, 1.0);
  EXPECT_EQ(f.scenario.hoist->drive.max_speed_mps, 0.4);
  EXPECT_EQ(f.scenario.hoist->drum_mass_kg, 20.0);
  EXPECT_FALSE(scenario::load_scenario_file(write_temp("world_reader_no_hoist.yaml", "plant: {}\n"))
                   .scenario.hoist.has_value());
  const std::string outside =
      scenario_issues("plant:\n  rope_length_m: 6.0\n  hoist: {max_rope_length_m: 5.0}\n");
  EXPECT_NE(outside.find("plant.hoist.initial_rope_length_m"), std::string::npos) << outside;
  const std::string bus_key = scenario_issues("plant:\n  hoist: {node_id: 4}\n");
  EXPECT_NE(bus_key.find("plant.hoist.node_id"), std::string::npos) << bus_key;
  const std::string sim = sim_issues("plant:\n  hoist: {}\n");
  EXPECT_NE(sim.find("plant.hoist"), std::string::npos) << sim;
}

// crane-scenario reads the daemon's own file: its CAN and real-time sections are checked with the
// daemon's reader (a misspelt key there is still an error naming it) and not used.
TEST(WorldReader, CraneScenarioReadsTheDaemonsOwnFile) {
  for (const char* file : {"/config/antiswayd.yaml", "/config/sim/daemon-sim.yaml"}) {
    const scenario::ScenarioFile f =
        scenario::load_scenario_file(std::string(ANTISWAY_SOURCE_DIR) + file);
    EXPECT_TRUE(f.daemon_sections_ignored) << file;
  }
  EXPECT_FALSE(scenario::load_scenario_file(std::string(ANTISWAY_SOURCE_DIR) + "/config/paper.yaml")
                   .daemon_sections_ignored);
  const std::string s = scenario_issues("can:\n  bitrate_bpz: 1000000\n");
  EXPECT_NE(s.find("can.bitrate_bpz"), std::string::npos) << s;
}

}  // namespace
}  // namespace antisway
