#include "tools/scenario/scenario_config.hpp"

#include <algorithm>
#include <cmath>

namespace antisway::scenario {

using config::Range;
using config::Section;

bool ScenarioConfig::forward_pressed(double t) const {
  for (const auto& b : buttons) {
    if (b.forward && t >= b.press_s && t < b.release_s) return true;
  }
  return false;
}

bool ScenarioConfig::backward_pressed(double t) const {
  for (const auto& b : buttons) {
    if (!b.forward && t >= b.press_s && t < b.release_s) return true;
  }
  return false;
}

double ScenarioConfig::disturbance_n(double t) const {
  double f = 0.0;
  for (const auto& d : disturbances) {
    if (t >= d.start_s && t < d.end_s) f += d.force_n;
  }
  return f;
}

double ScenarioConfig::first_press_s() const {
  return buttons.empty() ? std::nan("") : buttons.front().press_s;
}

double ScenarioConfig::first_release_s() const {
  return buttons.empty() ? std::nan("") : buttons.front().release_s;
}

double ScenarioConfig::last_release_s() const {
  double t = std::nan("");
  for (const auto& b : buttons) t = std::isnan(t) ? b.release_s : std::max(t, b.release_s);
  return t;
}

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
  f.scenario.buttons = {ButtonPress{true, 1.0, 6.0}};
  f.scenario.disturbances = {DisturbanceStep{}};
  return f;
}

namespace {

void read_plant(Section s, sim::PlantParams& p) {
  s.number("cart_mass_kg", p.crane.cart_mass_kg, Range::positive());
  s.number("payload_mass_kg", p.crane.payload_mass_kg, Range::positive());
  s.number("rope_length_m", p.crane.rope_length_m, Range::positive());
  s.number("cart_viscous_friction_ns_per_m", p.crane.cart_viscous_friction_ns_per_m,
           Range::non_negative());
  s.number("rope_damping_nms_per_rad", p.crane.rope_damping_nms_per_rad, Range::non_negative());
  s.number("gravity_mps2", p.crane.gravity_mps2, Range::positive());
  s.number("coulomb_static_n", p.coulomb_static_n, Range::non_negative());
  s.number("coulomb_sliding_n", p.coulomb_sliding_n, Range::non_negative());
  s.number("max_substep_s", p.max_substep_s, Range::closed(1e-7, 1e-3));
  if (p.coulomb_sliding_n > p.coulomb_static_n) {
    s.error("coulomb_sliding_n", "sliding friction exceeds the static (break-away) friction");
  }
  s.finish();
}

void read_channel(Section s, sim::SensorChannelParams& p) {
  s.number("noise_std", p.noise_std, Range::non_negative());
  s.number("resolution", p.resolution, Range::non_negative());
  s.integer("delay_samples", p.delay_samples, Range::closed(0, 10000));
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
  s.number("duration_s", c.duration_s, Range::positive());
  int seed = static_cast<int>(c.seed);
  if (s.integer("seed", seed, Range::closed(0, 2147483647))) c.seed = static_cast<unsigned>(seed);
  if (s.has("buttons")) {
    c.buttons.clear();
    for (Section b : s.list("buttons")) {
      ButtonPress press;
      int dir = 0;
      if (b.choice("direction", {"forward", "backward"}, dir)) press.forward = dir == 0;
      b.number("press_s", press.press_s, Range::non_negative());
      b.number("release_s", press.release_s, Range::non_negative());
      if (press.release_s <= press.press_s) b.error("release_s", "release must come after press_s");
      b.finish();
      c.buttons.push_back(press);
    }
  }
  if (s.has("disturbances")) {
    c.disturbances.clear();
    for (Section d : s.list("disturbances")) {
      DisturbanceStep step;
      d.number("start_s", step.start_s, Range::non_negative());
      d.number("end_s", step.end_s, Range::non_negative());
      d.number("force_n", step.force_n, Range::any());
      if (step.end_s <= step.start_s) d.error("end_s", "end_s must come after start_s");
      d.finish();
      c.disturbances.push_back(step);
    }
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
  read_plant(root.child("plant"), f.scenario.plant);
  read_scenario(root.child("scenario"), f.scenario);
  read_sensors(root.child("sensors"), f.scenario.sensors);
  f.scenario.sensors.seed = f.scenario.seed;
  root.finish();
  log.throw_if_any();
  return f;
}

}  // namespace antisway::scenario
