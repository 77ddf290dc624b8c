#pragma once
// crane-scenario's scenario: the controller's configuration and the simulated world it runs
// against, from a YAML file read strictly. The plant, sensor channel and timeline sections are
// crane-sim's too, read by the one reader with the one set of limits (tools/sim/world_reader.hpp).

#include <optional>
#include <string>
#include <vector>

#include "daemon/config/controller_config.hpp"
#include "tools/sim/hoist_plant.hpp"
#include "tools/sim/nonlinear_crane.hpp"
#include "tools/sim/sensors.hpp"
#include "tools/sim/timeline.hpp"

namespace antisway::scenario {

// The simulated world the controller runs against: the plant (which differs from the controller's
// model), the operator's button timeline, the external force, and the sensors.
// The timeline (buttons, disturbances) is the one crane-sim's files have (tools/sim/timeline.hpp).
struct ScenarioConfig : sim::Timeline {
  sim::PlantParams plant;
  // plant.hoist: the plant is sim::CraneWithHoist, its hoist driven by the {axis: hoist}
  // presses through the daemon's hoist reference; absent, the fixed-rope sim::NonlinearCrane.
  std::optional<sim::HoistPlantSettings> hoist;
  sim::SensorParams sensors;
  unsigned seed = 1;
};

// A scenario file: the controller sections (see controller_config.hpp) plus plant, scenario
// (duration_s, seed, buttons, disturbances), sensors (per channel noise_std, delay_samples,
// resolution, offset).
struct ScenarioFile {
  std::string description;  // top-level `description`: what the case is and why (free text)
  bool daemon_sections_ignored = false;  // the daemon's file: can, rt, ... checked, not used
  config::ControllerConfig controller;
  ScenarioConfig scenario;
};

// The paper's section V: button 1-6 s, plant cart 49.4 kg, 10 Ns/m, Coulomb 150 N, +500 N from 9 s.
ScenarioFile paper_scenario();

// Loads a YAML scenario file (defaults: paper_scenario()). Throws config::ConfigError with every
// issue.
ScenarioFile load_scenario_file(const std::string& path);

}  // namespace antisway::scenario
