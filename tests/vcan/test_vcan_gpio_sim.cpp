// The operator's GPIO buttons on a real GPIO chip: the kernel's simulator gpio-sim, a chip made
// through configfs (/sys/kernel/config/gpio-sim), its line levels set through the simulator's
// sysfs pulls (/sys/devices/platform/<dev>/<chip>/sim_gpioN/pull), read by drivers::GpioInputs
// through libgpiod and the kernel's GPIO character device as antiswayd reads them.
//
// Independent truth: the levels this test puts on the lines, the debounce rule as the README states
// it (a change counts after `debounce_samples` equal samples, one sample per control cycle), the
// paper's rule for both buttons (none), the kernel's errors (ENOENT, EINVAL, EBUSY, ENODEV) and,
// for the daemon's reaction to lines lost while the cart runs, crane-sim's true plant in lockstep:
// the same run with the operator's release read on the loss's tick, and the paper's figures.
//
// Needs gpio-sim: run under  WITH_VCAN_GPIO_SIM=1 tools/with-vcan.sh ctest -L vcan -R gpio_sim
// (the VM's kernel gets gpio-sim built for it). Without gpio-sim the test is skipped (77), unless
// with-vcan.sh said it provides it (ANTISWAY_WITH_GPIO_SIM=1): then its absence is a failure.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "daemon/core/supervisor.hpp"
#include "drivers/devices/operator_inputs.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

using drivers::ButtonState;
using drivers::GpioInputs;
using drivers::GpioInputsConfig;
using drivers::InputHealth;

const std::string kConfigfs = "/sys/kernel/config/gpio-sim";

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path + ": " + std::strerror(errno));
  std::string s;
  std::getline(in, s);
  return s;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.flush();
  if (!out) throw std::runtime_error("cannot write '" + text + "' to " + path);
}

// One gpio-sim device with one bank of `lines` lines, live while the object lives (or until
// remove()). Lines start pulled down (low), as gpio-sim makes them.
class SimChip {
 public:
  explicit SimChip(unsigned lines) {
    static int serial = 0;
    dir_ = kConfigfs + "/antisway-" + std::to_string(getpid()) + "-" + std::to_string(serial++);
    if (mkdir(dir_.c_str(), 0755) != 0 || mkdir((dir_ + "/bank0").c_str(), 0755) != 0) {
      throw std::runtime_error("cannot make " + dir_ + "/bank0: " + std::strerror(errno));
    }
    write_text(dir_ + "/bank0/num_lines", std::to_string(lines));
    write_text(dir_ + "/live", "1");
    live_ = true;
    chip_ = read_text(dir_ + "/bank0/chip_name");
    lines_dir_ = "/sys/devices/platform/" + read_text(dir_ + "/dev_name") + "/" + chip_;
  }
  ~SimChip() {
    try {
      remove();
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
    rmdir((dir_ + "/bank0").c_str());
    rmdir(dir_.c_str());
  }
  SimChip(const SimChip&) = delete;
  SimChip& operator=(const SimChip&) = delete;

  const std::string& name() const { return chip_; }
  // The level an input line reads: the simulator's pull.
  void set(unsigned line, bool high) {
    write_text(lines_dir_ + "/sim_gpio" + std::to_string(line) + "/pull",
               high ? "pull-up" : "pull-down");
  }
  // The device goes away with its chip, as an unplugged GPIO expander does.
  void remove() {
    if (!live_) return;
    write_text(dir_ + "/live", "0");
    live_ = false;
  }

 private:
  std::string dir_, chip_, lines_dir_;
  bool live_ = false;
};

GpioInputsConfig config_for(const SimChip& chip, unsigned debounce, bool active_low) {
  GpioInputsConfig c;
  c.chip = chip.name();
  c.forward_line = 2;  // not the defaults 0 and 1: the configured offsets are the ones read
  c.backward_line = 5;
  c.debounce_samples = debounce;
  c.active_low = active_low;
  c.consumer = "antisway-test";
  return c;
}

constexpr ButtonState kNone{};
constexpr ButtonState kForward{true, false};
constexpr ButtonState kBackward{false, true};

TEST(GpioSim, PressAndReleaseOfEachButtonActiveHigh) {
  SimChip chip(8);
  GpioInputs in(config_for(chip, 1, false));
  EXPECT_EQ(in.update(0), kNone);  // all lines low: released
  EXPECT_EQ(in.health(), InputHealth::kOk);
  chip.set(2, true);
  EXPECT_EQ(in.update(0), kForward);
  chip.set(2, false);
  EXPECT_EQ(in.update(0), kNone);
  chip.set(5, true);
  EXPECT_EQ(in.update(0), kBackward);
  chip.set(5, false);
  EXPECT_EQ(in.update(0), kNone);
  // Lines that are not the buttons' change nothing.
  for (unsigned line : {0u, 1u, 3u, 4u, 6u, 7u}) chip.set(line, true);
  EXPECT_EQ(in.update(0), kNone);
  EXPECT_EQ(in.read_errors(), 0u);
}

TEST(GpioSim, ActiveLowReadsALowLineAsPressed) {
  SimChip chip(8);
  chip.set(2, true);  // pull-ups on both buttons: released
  chip.set(5, true);
  GpioInputs in(config_for(chip, 1, true));
  EXPECT_EQ(in.update(0), kNone);
  chip.set(2, false);  // forward to ground
  EXPECT_EQ(in.update(0), kForward);
  chip.set(2, true);
  chip.set(5, false);
  EXPECT_EQ(in.update(0), kBackward);
  chip.set(5, true);
  EXPECT_EQ(in.update(0), kNone);
}

// debounce_samples 5 at one sample per control cycle: 5 ms at 1 kHz. A bounce of 4 samples
// (4 ms) never counts; the 5th equal sample does, for the press and for the release alike.
TEST(GpioSim, BounceShorterThanTheDebounceIsIgnoredLongerIsTaken) {
  SimChip chip(8);
  chip.set(2, true);
  chip.set(5, true);
  GpioInputs in(config_for(chip, 5, true));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(in.update(0), kNone);
  chip.set(2, false);  // contact closes for 4 samples, then bounces open
  for (int i = 1; i <= 4; ++i) EXPECT_EQ(in.update(0), kNone) << "pressed sample " << i;
  chip.set(2, true);
  EXPECT_EQ(in.update(0), kNone);
  chip.set(2, false);  // now it stays closed: taken on the 5th sample
  for (int i = 1; i <= 4; ++i) EXPECT_EQ(in.update(0), kNone) << "pressed sample " << i;
  EXPECT_EQ(in.update(0), kForward) << "pressed sample 5";
  chip.set(2, true);  // release chatter: 3 open samples, one closed, then open for good
  for (int i = 1; i <= 3; ++i) EXPECT_EQ(in.update(0), kForward) << "released sample " << i;
  chip.set(2, false);
  EXPECT_EQ(in.update(0), kForward);
  chip.set(2, true);
  for (int i = 1; i <= 4; ++i) EXPECT_EQ(in.update(0), kForward) << "released sample " << i;
  EXPECT_EQ(in.update(0), kNone) << "released sample 5";
}

TEST(GpioSim, BothButtonsAtOnceReadAsNone) {
  SimChip chip(8);
  chip.set(2, true);
  chip.set(5, true);
  GpioInputs in(config_for(chip, 1, true));
  chip.set(2, false);
  EXPECT_EQ(in.update(0), kForward);
  chip.set(5, false);  // backward as well
  EXPECT_EQ(in.update(0), kNone);
  EXPECT_TRUE(in.both_pressed());
  chip.set(2, true);  // let go of forward: backward alone
  EXPECT_EQ(in.update(0), kBackward);
  EXPECT_FALSE(in.both_pressed());
}

// With a hoist the up and down buttons are two more lines (here 6 and 0: any offsets), decoded
// like the travel's (polarity, debounce, both at once as none) and independent of them: the
// operator lifts while travelling. Without the hoist's buttons those lines are not read.
TEST(GpioSim, HoistUpAndDownOnTheirOwnLinesBesideTheTravel) {
  SimChip chip(8);
  for (unsigned line : {0u, 2u, 5u, 6u}) chip.set(line, true);  // pull-ups: all released
  GpioInputsConfig c = config_for(chip, 1, true);
  c.hoist_buttons = true;
  c.hoist_up_line = 6;
  c.hoist_down_line = 0;
  {
    GpioInputs in(c);
    EXPECT_EQ(in.update(0), kNone);
    chip.set(6, false);
    EXPECT_EQ(in.update(0), (ButtonState{false, false, true, false})) << "up";
    chip.set(2, false);
    EXPECT_EQ(in.update(0), (ButtonState{true, false, true, false})) << "forward and up";
    chip.set(6, true);
    chip.set(0, false);
    EXPECT_EQ(in.update(0), (ButtonState{true, false, false, true})) << "forward and down";
    chip.set(6, false);
    EXPECT_EQ(in.update(0), kForward) << "up and down at once: neither";
    EXPECT_TRUE(in.both_hoist_pressed());
    EXPECT_FALSE(in.both_pressed());
  }                         // its lines released
  c.hoist_buttons = false;  // the same levels without the hoist's buttons
  GpioInputs travel_only(c);
  EXPECT_EQ(travel_only.update(0), kForward);
  c.hoist_buttons = true;
  c.hoist_up_line = 5;  // the backward button's
  try {
    GpioInputs clash(c);
    FAIL() << "a line used twice was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hoist's up button uses line 5"), std::string::npos)
        << e.what();
  }
}

std::string constructor_error(const GpioInputsConfig& c) {
  try {
    GpioInputs in(c);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(GpioSim, ChipMissingAtStartLineBeyondTheChipOrTakenGiveClearErrors) {
  std::string gone;
  {
    SimChip chip(8);
    gone = chip.name();
  }
  GpioInputsConfig c;
  c.chip = gone;  // a chip that was there and is not any more
  const std::string missing = constructor_error(c);
  EXPECT_NE(missing.find("cannot open chip '" + gone + "'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("No such file or directory"), std::string::npos) << missing;

  SimChip chip(4);
  c = config_for(chip, 1, true);  // backward line 5 of a 4-line chip
  const std::string beyond = constructor_error(c);
  EXPECT_NE(beyond.find("backward button line 5 of chip '" + chip.name() + "'"), std::string::npos)
      << beyond;
  c.backward_line = 3;
  GpioInputs first(c);
  const std::string busy = constructor_error(c);  // the same lines a second time
  EXPECT_NE(busy.find("cannot request forward button line 2 of chip '" + chip.name() + "'"),
            std::string::npos)
      << busy;
  EXPECT_NE(busy.find("Device or resource busy"), std::string::npos) << busy;
}

TEST(GpioSim, LinesLostWhileRunningReadReleasedForGood) {
  SimChip chip(8);
  chip.set(2, true);
  chip.set(5, true);
  GpioInputs in(config_for(chip, 1, true));
  chip.set(2, false);
  ASSERT_EQ(in.update(0), kForward);
  chip.remove();  // the held button's chip goes away
  EXPECT_EQ(in.update(0), kNone);
  EXPECT_EQ(in.health(), InputHealth::kLinesLost);
  EXPECT_TRUE(in.lines_lost());
  EXPECT_EQ(in.read_errors(), 1u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(in.update(0), kNone);
  EXPECT_EQ(in.health(), InputHealth::kLinesLost);
  EXPECT_EQ(in.read_errors(), 1u);  // no reads once lost
}

// ---- the daemon's reaction ----------------------------------------------------------------------

constexpr double kOmega = 2.557;  // sqrt(9.81 / 1.5) of the paper's crane
constexpr double kGravity = 9.81;
constexpr double kRadToDeg = 57.29577951308232;
constexpr double kPressS = 1.0;
constexpr double kLostS = 4.0;  // the cart has run at 1 m/s for about 2 s

std::size_t row_at(const crane_sim::LockstepResult& r, double t) {
  for (std::size_t i = 0; i < r.trace.size(); ++i) {
    if (r.trace[i].t_s >= t) return i;
  }
  return r.trace.size() - 1;
}

// The daemon's control logic (RtCycle + MPC + supervisor, as antiswayd assembles them with
// buttons.source gpio) against crane-sim in lockstep, the forward button on a gpio-sim chip
// (lines 0 and 1, active low, 5 samples: the defaults), pressed at 1 s and held. At
// `end_tick` the chip goes away (lose = true), or the operator lets go `release_lead` ticks before
// (lose = false), which with the 5-sample debounce is read as released on the same tick.
struct DaemonRun {
  crane_sim::LockstepResult r;
  std::uint64_t press_tick = 0, end_tick = 0;
  bool lines_lost = false;
};

DaemonRun run_daemon(bool lose, std::uint64_t end_tick, std::uint64_t release_lead) {
  SimChip chip(2);
  chip.set(0, true);  // pull-ups: released
  chip.set(1, true);
  GpioInputsConfig gc;
  gc.chip = chip.name();
  GpioInputs buttons(gc);

  crane_sim::LockstepOptions o;
  o.controller = scenario::paper_scenario().controller;
  o.scheme = control::SchemeKind::kMpcPid;
  o.sim.disturbances.clear();
  o.sim.buttons.clear();  // the person presses the GPIO button, not crane-sim's I/O module
  o.can.buttons.source = config::ButtonSource::kGpio;
  o.external_buttons = &buttons;
  o.duration_s = 12.0;  // 8 s after the loss: the stop and the sway it leaves have settled
  DaemonRun run;
  run.end_tick = end_tick;
  o.before_tick = [&](double t, crane_sim::LockstepHooks& h) {
    if (run.press_tick == 0 && t >= kPressS) {
      chip.set(0, false);
      run.press_tick = h.tick;
    }
    if (run.end_tick == 0 && t >= kLostS) run.end_tick = h.tick;  // the first run picks it
    if (run.end_tick == 0) return;
    if (lose && h.tick == run.end_tick) chip.remove();
    if (!lose && h.tick + release_lead == run.end_tick) chip.set(0, true);
  };
  run.r = crane_sim::run_lockstep(o);
  run.lines_lost = buttons.lines_lost();
  return run;
}

// The cart stopped by a lost GPIO chip stops exactly as if the operator had let go on that tick:
// same reference, same plant, tick by tick; that stop is the scheme's anti-sway stop.
TEST(GpioSim, DaemonLinesLostWhileRunningReadReleasedAndTheCartStopsWithAntiSway) {
  const DaemonRun lost = run_daemon(true, 0, 0);
  const crane_sim::LockstepResult& r = lost.r;
  ASSERT_TRUE(r.commissioned);
  ASSERT_NE(lost.press_tick, 0u);
  ASSERT_NE(lost.end_tick, 0u);
  ASSERT_FALSE(r.trace.empty());

  // The press: taken on its 5th sample, 4 cycles after the tick that saw it first (its row
  // found by crane time: ticks before commissioning ended sent no SYNC and have no row).
  const double press_t = r.sim_time_per_tick[lost.press_tick];
  const std::size_t press = row_at(r, press_t);
  EXPECT_EQ(r.trace[press + 3].w_mps, 0.0);
  EXPECT_EQ(r.trace[press + 4].w_mps, 1.0);
  const double lost_t = r.sim_time_per_tick[lost.end_tick];
  EXPECT_NEAR(r.trace[row_at(r, lost_t - 0.01)].cart_vel_mps, 1.0, 0.05);

  // The loss: the first read after it fails (the same tick), logged with its reason.
  std::optional<double> event_at;
  for (const core::CoreEvent& e : r.events) {
    if (e.kind == core::EventKind::kButtonsLost && !event_at) {
      event_at = r.sim_time_at(e.time_ns);
      EXPECT_STREQ(e.reason, "button GPIO lines lost (chip gone): released until restart");
    }
  }
  ASSERT_TRUE(event_at.has_value());
  const double reaction_s = *event_at - lost_t;
  EXPECT_GE(reaction_s, 0.0);
  EXPECT_LE(reaction_s, 0.001 + 1e-9);  // at most one control cycle
  EXPECT_TRUE(lost.lines_lost);
  const std::size_t lost_row = row_at(r, *event_at);
  for (std::size_t i = lost_row; i < r.trace.size(); ++i) {
    ASSERT_EQ(r.trace[i].w_mps, 0.0) << "t=" << r.trace[i].t_s;
  }
  // A stop by the scheme, as on the operator's release: not the supervisor's stop, not a fault.
  for (const core::CoreEvent& e : r.events) {
    if (e.kind == core::EventKind::kStateChange || e.kind == core::EventKind::kFault) {
      EXPECT_NE(e.to, static_cast<std::uint8_t>(core::SupervisorState::kStopping)) << e.reason;
      EXPECT_NE(e.to, static_cast<std::uint8_t>(core::SupervisorState::kFault)) << e.reason;
    }
  }

  // The operator's release read on the same tick (let go 4 ticks before: 5 samples).
  const DaemonRun release = run_daemon(false, lost.end_tick, 4);
  EXPECT_FALSE(release.lines_lost);
  ASSERT_EQ(release.r.trace.size(), r.trace.size());
  for (std::size_t i = 0; i < r.trace.size(); ++i) {
    const ctl::TraceRow &a = r.trace[i], &b = release.r.trace[i];
    ASSERT_EQ(a.w_mps, b.w_mps) << "t=" << a.t_s;
    ASSERT_NEAR(a.cart_pos_m, b.cart_pos_m, 1e-9) << "t=" << a.t_s;
    ASSERT_NEAR(a.cart_vel_mps, b.cart_vel_mps, 1e-9) << "t=" << a.t_s;
    ASSERT_NEAR(a.theta_rad, b.theta_rad, 1e-9) << "t=" << a.t_s;
  }

  // The distance from the loss and the sway left (largest amplitude over the last second).
  // Bounds: the paper's release stop (0.53 m, 1.9-2.9 deg in section V) with the margin the
  // I/O-module row uses; an abrupt stop from 1 m/s would leave v omega / g = 0.26 rad (15 deg).
  const std::vector<ctl::TraceRow>& t = r.trace;
  double worst_v = 0.0, worst_amp = 0.0;
  for (std::size_t i = row_at(r, t.back().t_s - 1.0); i < t.size(); ++i) {
    worst_v = std::max(worst_v, std::abs(t[i].cart_vel_mps));
    worst_amp = std::max(worst_amp, std::hypot(t[i].theta_rad, t[i].theta_dot_radps / kOmega));
  }
  const double stop_m = t.back().cart_pos_m - t[lost_row].cart_pos_m;
  EXPECT_GT(stop_m, 0.0);
  EXPECT_LT(stop_m, 0.8);
  EXPECT_LT(worst_amp * kRadToDeg, 3.5);
  EXPECT_LT(worst_amp, 0.25 * 1.0 * kOmega / kGravity);
  std::printf(
      "FAULT-ROW GPIO button lines lost: reaction %.0f ms, stop distance %.3f m, "
      "residual sway %.2f deg (cart speed in the last second up to %.3f m/s)\n",
      reaction_s * 1e3, stop_m, worst_amp * kRadToDeg, worst_v);
}

}  // namespace
}  // namespace antisway

// Skipped (77) without gpio-sim, unless with-vcan.sh said it provides it.
int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  struct stat st {};
  if (stat(antisway::kConfigfs.c_str(), &st) != 0) {
    const char* promised = std::getenv("ANTISWAY_WITH_GPIO_SIM");
    if (promised != nullptr && std::string(promised) == "1") {
      std::fprintf(stderr, "FAIL: %s is missing although with-vcan.sh provides gpio-sim\n",
                   antisway::kConfigfs.c_str());
      return 1;
    }
    std::fprintf(stderr,
                 "SKIP: no gpio-sim here (%s); run: WITH_VCAN_GPIO_SIM=1 tools/with-vcan.sh "
                 "ctest -L vcan -R gpio_sim\n",
                 antisway::kConfigfs.c_str());
    return 77;
  }
  return RUN_ALL_TESTS();
}
