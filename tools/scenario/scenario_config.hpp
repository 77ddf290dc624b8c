#pragma once

#include <limits>
#include <string>
#include <vector>

#include "daemon/config/controller_config.hpp"
#include "tools/sim/nonlinear_crane.hpp"
#include "tools/sim/sensors.hpp"

namespace antisway::scenario {

struct ButtonPress {
  bool forward = true;
  double press_s = 1.0;
  double release_s = 6.0;
};

struct DisturbanceStep {
  double start_s = 9.0;
  double end_s = std::numeric_limits<double>::infinity();
  double force_n = 500.0;  // on the cart, positive forward
};

// The simulated world the controller runs against: the plant (which differs from the controller's
// model), the operator's button timeline, the external force, and the sensors.
struct ScenarioConfig {
  sim::PlantParams plant;
  double duration_s = 15.0;
  std::vector<ButtonPress> buttons;
  std::vector<DisturbanceStep> disturbances;
  sim::SensorParams sensors;
  unsigned seed = 1;

  bool forward_pressed(double t_s) const;
  bool backward_pressed(double t_s) const;
  double disturbance_n(double t_s) const;
  // The time of the first release (end of the first press), NaN without buttons.
  double first_release_s() const;
  double first_press_s() const;
  double last_release_s() const;  // the latest release of any press, NaN without buttons
};

// A scenario file: the controller sections (see controller_config.hpp) plus plant, scenario,
// sensors.
struct ScenarioFile {
  std::string description;  // top-level `description`: what the case is and why (free text)
  config::ControllerConfig controller;
  ScenarioConfig scenario;
};

// The paper's section V: button 1-6 s, plant cart 49.4 kg, 10 Ns/m, Coulomb 150 N, +500 N from 9 s.
ScenarioFile paper_scenario();

// Loads a YAML scenario file (defaults: paper_scenario()). Throws config::ConfigError with every
// issue.
ScenarioFile load_scenario_file(const std::string& path);

}  // namespace antisway::scenario
