// The paper scenario moved to another control cycle, the way the daemon's configuration moves
// (daemon/config/cycle_period.hpp: MPC period and inclinometer delay kept in seconds).
#pragma once

#include "daemon/config/cycle_period.hpp"
#include "tools/scenario/scenario_config.hpp"
#include "tools/sim/sensors.hpp"

namespace antisway::test {

inline scenario::ScenarioFile paper_scenario_at_cycle(double cycle_s) {
  scenario::ScenarioFile f = scenario::paper_scenario();
  const double base_cycle_s = f.controller.scheme.pid.period_s;
  f.controller = config::at_cycle_period(f.controller, cycle_s);
  f.scenario.sensors = sim::at_sample_period(f.scenario.sensors, base_cycle_s, cycle_s);
  return f;
}

}  // namespace antisway::test
