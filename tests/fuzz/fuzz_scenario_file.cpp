// Fuzz target: YAML text into the two scenario readers, crane-scenario's (load_scenario_file,
// tools/scenario/scenario_config.hpp) and crane-sim's (load_sim_scenario,
// tools/crane_sim/sim_scenario.hpp), which share the plant, sensor channel and timeline reader
// (tools/sim/world_reader.hpp). The text is handed over as a file (an anonymous memfd named
// through /proc/self/fd, as fuzz_config_loader does). Each reader must either return a scenario
// or throw ConfigError with at least one issue naming the file; any other exception is a bug and
// aborts, so libFuzzer keeps the input. What loaded is what the readers promise: a plant with
// positive masses, rope and gravity, sliding friction not above the static one, sub-steps and
// sensor delays within their limits, buttons released after they are pressed, disturbances
// ending after they start, a positive finite duration.

#include <sys/mman.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

#include "common/config/config_error.hpp"
#include "tests/fuzz/fuzz_input.hpp"
#include "tools/crane_sim/sim_scenario.hpp"
#include "tools/scenario/scenario_config.hpp"
#include "tools/sim/world_reader.hpp"

namespace {

namespace sim = antisway::sim;

int input_fd() {
  static const int fd = [] {
    const int f = memfd_create("fuzz_scenario_file", 0);
    if (f < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    return f;
  }();
  return fd;
}

void write_input(int fd, const std::uint8_t* data, std::size_t size) {
  FUZZ_CHECK(ftruncate(fd, 0) == 0);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    FUZZ_CHECK(n > 0);
    done += static_cast<std::size_t>(n);
  }
}

void check_plant(const sim::PlantParams& p) {
  FUZZ_CHECK(std::isfinite(p.crane.cart_mass_kg) && p.crane.cart_mass_kg > 0);
  FUZZ_CHECK(std::isfinite(p.crane.payload_mass_kg) && p.crane.payload_mass_kg > 0);
  FUZZ_CHECK(std::isfinite(p.crane.rope_length_m) && p.crane.rope_length_m > 0);
  FUZZ_CHECK(std::isfinite(p.crane.gravity_mps2) && p.crane.gravity_mps2 > 0);
  FUZZ_CHECK(p.crane.cart_viscous_friction_ns_per_m >= 0);
  FUZZ_CHECK(p.crane.rope_damping_nms_per_rad >= 0);
  FUZZ_CHECK(p.coulomb_sliding_n >= 0 && p.coulomb_sliding_n <= p.coulomb_static_n);
  FUZZ_CHECK(std::isfinite(p.coulomb_static_n));
  FUZZ_CHECK(p.stick_velocity_mps > 0 && std::isfinite(p.stick_velocity_mps));
  FUZZ_CHECK(p.max_substep_s >= sim::kMinSubstepS && p.max_substep_s <= sim::kMaxSubstepS);
}

void check_channel(const sim::SensorChannelParams& c) {
  FUZZ_CHECK(std::isfinite(c.noise_std) && c.noise_std >= 0);
  FUZZ_CHECK(c.delay_samples >= 0 && c.delay_samples <= sim::kMaxDelaySamples);
}

void check_timeline(const sim::Timeline& t) {
  FUZZ_CHECK(std::isfinite(t.duration_s) && t.duration_s > 0);
  for (const sim::ButtonPress& b : t.buttons) {
    FUZZ_CHECK(std::isfinite(b.press_s) && b.press_s >= 0);
    FUZZ_CHECK(std::isfinite(b.release_s) && b.release_s > b.press_s);
  }
  for (const sim::DisturbanceStep& d : t.disturbances) {
    FUZZ_CHECK(std::isfinite(d.start_s) && d.start_s >= 0);
    FUZZ_CHECK(d.end_s > d.start_s);  // may be +inf: forever
    FUZZ_CHECK(std::isfinite(d.force_n));
  }
}

void check_sensors(const sim::SensorParams& s) {
  check_channel(s.cart_position);
  check_channel(s.cart_velocity);
  check_channel(s.theta);
}

// Runs one reader: a scenario, or ConfigError naming the file; anything else aborts.
template <typename Load, typename Check>
void run_reader(const char* name, const std::string& path, Load load, Check check) {
  try {
    check(load(path));
  } catch (const antisway::config::ConfigError& e) {
    FUZZ_CHECK(!e.issues().empty());
    for (const auto& issue : e.issues()) FUZZ_CHECK(issue.file == path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s threw %s (not ConfigError): %s\n", name, typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "%s threw a non-std exception\n", name);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;  // scenario files are small; long inputs only slow the search
  const int fd = input_fd();
  write_input(fd, data, size);
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  run_reader("load_scenario_file", path, antisway::scenario::load_scenario_file,
             [](const antisway::scenario::ScenarioFile& f) {
               check_plant(f.scenario.plant);
               check_sensors(f.scenario.sensors);
               check_timeline(f.scenario);
             });
  run_reader("load_sim_scenario", path, antisway::crane_sim::load_sim_scenario,
             [](const antisway::crane_sim::SimScenario& s) {
               check_plant(s.plant);
               check_sensors(s.sensors);
               check_timeline(s);
             });
  return 0;
}
