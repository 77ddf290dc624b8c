#include "tools/scenario/scenario_config.hpp"

#include <limits>

#include "daemon/config/daemon_config.hpp"
#include "tools/sim/world_reader.hpp"

namespace antisway::scenario {

using config::Range;
using config::Section;

ScenarioFile paper_scenario() {
  ScenarioFile f;
  f.controller = config::paper_controller_config();
  sim::PlantParams& p = f.scenario.plant;
  p.crane = f.controller.scheme.mpc.model;
  p.crane.cart_mass_kg = 49.4;
  p.crane.cart_viscous_friction_ns_per_m = 10.0;
  p.coulomb_static_n = 150.0;
  p.coulomb_sliding_n = 150.0;
  // The estimator matched to the simulated sensors, as config/paper.yaml has it:
  // sqrt(noise^2 + resolution^2 / 12) per channel and the inclinometer's 10-sample delay.
  control::EstimatorConfig& e = f.controller.estimator;
  e.cart_position_noise_m = 3.0e-6;
  e.cart_velocity_noise_mps = 1.0e-3;
  e.theta_noise_rad = 3.6e-4;
  e.theta_delay_steps = 10;
  f.scenario.buttons = {sim::ButtonPress{true, 1.0, 6.0}};
  f.scenario.disturbances = {
      sim::DisturbanceStep{9.0, std::numeric_limits<double>::infinity(), 500.0}};
  return f;
}

namespace {

void read_channel(Section s, sim::SensorChannelParams& p) {
  sim::read_channel_noise_and_delay(s, p);
  s.number("resolution", p.resolution, Range::non_negative());
  s.number("offset", p.offset, Range::any());
  s.finish();
}

void read_sensors(Section s, sim::SensorParams& p) {
  read_channel(s.child("cart_position"), p.cart_position);
  read_channel(s.child("cart_velocity"), p.cart_velocity);
  read_channel(s.child("theta"), p.theta);
  s.finish();
}

void read_scenario(Section s, ScenarioConfig& c) {
  int seed = static_cast<int>(c.seed);
  if (s.integer("seed", seed, Range::closed(0, 2147483647))) c.seed = static_cast<unsigned>(seed);
  sim::read_timeline(s, c);
  if (!c.hoist_buttons.empty() && !c.hoist) {
    s.error("buttons", "{axis: hoist} presses need a hoist: the plant has no hoist subsection");
  }
  s.finish();
}

}  // namespace

ScenarioFile load_scenario_file(const std::string& path) {
  ScenarioFile f = paper_scenario();
  config::IssueLog log(path);
  YAML::Node doc = config::parse_file(log);
  log.throw_if_any();
  Section root(log, doc, "");
  root.text("description", f.description);
  config::read_controller_config(root, f.controller);
  // The daemon's own file runs offline too: its CAN, real-time and safety sections are checked
  // as antiswayd checks them, and not used.
  for (const char* section : config::kDaemonOnlySections) {
    if (!root.has(section)) continue;
    config::DaemonConfig unused;
    config::read_daemon_sections(root, unused);
    f.daemon_sections_ignored = true;
    break;
  }
  sim::read_plant(root.child("plant"), f.scenario.plant, &f.scenario.hoist);
  read_scenario(root.child("scenario"), f.scenario);
  read_sensors(root.child("sensors"), f.scenario.sensors);
  if (f.scenario.hoist && root.log().empty()) {
    config::use_hoist_rope(f.controller, f.scenario.hoist->max_rope_length_m);
  }
  f.scenario.sensors.seed = f.scenario.seed;
  root.finish();
  log.throw_if_any();
  return f;
}

}  // namespace antisway::scenario
