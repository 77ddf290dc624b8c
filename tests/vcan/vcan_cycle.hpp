#pragma once
// The control cycle the whole-daemon vcan tests run at, and the configurations moved to it.
//
// The emulated VM does not sustain a 1 kHz loop of the whole daemon on every machine, so
// tools/vcan/run-calibrated.sh measures at the start of the vcan run what it holds (vcan-calibrate:
// antiswayd and crane-sim on vcan0 at 1, 2, 5, 10 ms) and exports the fastest cycle that held as
// ANTISWAY_VCAN_CYCLE_S (default 1 ms when run without it). The tests move the daemon's and
// crane-sim's files to that cycle the way daemon/config/cycle_period.hpp moves a controller
// configuration: SYNC = PID period = the cycle, the MPC period the shortest whole multiple of it
// not under 24 ms, the inclinometer delay (estimator and simulated sensor) kept at 10 ms. The
// offline comparisons use config::at_cycle_period on the same values.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <regex>
#include <stdexcept>
#include <string>

#include "daemon/config/cycle_period.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::vcan_test {

inline double env_seconds(const char* name, double fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  const double s = std::strtod(v, &end);
  if (end == v || *end != '\0' || !(s > 0.0) || s > 1.0) {
    throw std::invalid_argument(std::string(name) + "=" + v + ": not a time in (0, 1] s");
  }
  return s;
}

// The cycle (SYNC = PID period) of the whole-daemon vcan tests.
inline double cycle_s() { return env_seconds("ANTISWAY_VCAN_CYCLE_S", 0.001); }

// Loop ticks (= SYNCs = physics steps of crane-sim) in `crane_s` seconds of crane time.
inline std::uint64_t ticks_for(double crane_s) {
  return static_cast<std::uint64_t>(std::llround(crane_s / cycle_s()));
}

// The configured files' base cycle: config/sim/daemon-sim.yaml and config/sim/*.yaml run at 1 ms.
constexpr double kBaseCycleS = 0.001;
constexpr double kBaseMpcPeriodS = 0.024;

inline std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", s);
  return buf;
}

// A regex replacement that must change something (a file that no longer has the key is a
// finding, not a silent no-op).
inline std::string replace_all_required(const std::string& text, const std::string& pattern,
                                        const std::string& with) {
  const std::regex re(pattern);
  if (!std::regex_search(text, re)) {
    throw std::runtime_error("configuration text has no match for '" + pattern + "'");
  }
  return std::regex_replace(text, re, with);
}

// config/sim/daemon-sim.yaml's text at the cycle: can.sync_period_s, the inclinometer delay of
// the estimator, and pid / mpc sections (the file has none: they default to config/paper.yaml).
inline std::string daemon_yaml_at_cycle(const std::string& text, double c = cycle_s()) {
  std::string out =
      replace_all_required(text, "sync_period_s: [0-9.e-]+", "sync_period_s: " + seconds_text(c));
  std::smatch m;
  if (std::regex_search(out, m, std::regex("theta_delay_steps: ([0-9]+)"))) {
    const int steps = config::delay_steps_at_cycle(std::stoi(m[1].str()), kBaseCycleS, c);
    out = std::regex_replace(out, std::regex("theta_delay_steps: [0-9]+"),
                             "theta_delay_steps: " + std::to_string(steps));
  }
  return out + "\npid:\n  period_s: " + seconds_text(c) +
         "\nmpc:\n  period_s: " + seconds_text(config::mpc_period_at_cycle(kBaseMpcPeriodS, c)) +
         "\n";
}

// A crane-sim scenario's text at the cycle: each sensor's delay_samples (samples are physics
// steps, one per SYNC) kept in seconds, and timing.period_s (0x1006, which the daemon writes at
// commissioning, decides in lockstep; this only keeps the file consistent).
inline std::string sim_yaml_at_cycle(const std::string& text, double c = cycle_s()) {
  std::string out;
  const std::regex re("delay_samples: ([0-9]+)");
  auto begin = std::sregex_iterator(text.begin(), text.end(), re);
  std::size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    out += text.substr(last, static_cast<std::size_t>(it->position()) - last);
    out += "delay_samples: " +
           std::to_string(config::delay_steps_at_cycle(std::stoi((*it)[1].str()), kBaseCycleS, c));
    last = static_cast<std::size_t>(it->position() + it->length());
  }
  out += text.substr(last);
  if (out.find("\nsensors:") == std::string::npos && out.rfind("sensors:", 0) != 0) {
    // The file keeps crane-sim's default sensors (10 samples of inclinometer delay): say so at
    // this cycle.
    const int theta = crane_sim::paper_sim_scenario().sensors.theta.delay_samples;
    out += "\nsensors:\n  theta: {delay_samples: " +
           std::to_string(config::delay_steps_at_cycle(theta, kBaseCycleS, c)) + "}\n";
  }
  return std::regex_replace(out, std::regex("period_s: 0\\.001"), "period_s: " + seconds_text(c));
}

// The largest wake-up latency antiswayd measured over its run, from the statistics it prints at
// exit ("wake-up latency: n=... max=1234.5us ..."); nullopt if the log has none.
inline std::optional<double> run_max_wakeup_s(const std::string& daemon_log) {
  std::smatch m;
  if (!std::regex_search(daemon_log, m, std::regex("wake-up latency: [^\\n]* max=([0-9.]+)us"))) {
    return std::nullopt;
  }
  return std::stod(m[1].str()) * 1e-6;
}

// The calibration's maximum wake-up latency at the chosen cycle (0 when not calibrated).
inline double calibrated_max_wakeup_s() {
  const char* v = std::getenv("ANTISWAY_VCAN_WAKEUP_MAX_S");
  return v && *v ? std::strtod(v, nullptr) : 0.0;
}

// Slack for a wall-clock bound in the VM, derived from the latency measured there: an event the
// loop reacts to may wait for one stall of the loop, and its evidence (a log line written by the
// logging thread, a frame time-stamped by candump) for one more; plus 100 ms for the logging
// thread's 5 ms polls, candump's stamps against the log's (up to 50 ms apart) and the test's
// own polling. `run_max_s`: the daemon's own measurement of this run, if known.
inline double vm_slack_s(std::optional<double> run_max_s) {
  const double worst = std::max(run_max_s.value_or(0.0), calibrated_max_wakeup_s());
  return 0.1 + 2.0 * worst + 2.0 * cycle_s();
}

}  // namespace antisway::vcan_test
