// The fault table of the README, row by row, on the in-process bus: the daemon's control logic
// (RtCycle + MPC + Supervisor, assembled as antiswayd assembles them, with the open-loop
// fallback) against crane-sim in lockstep, each fault injected while the cart runs at 1 m/s.
// Independent truth: crane-sim's true plant (cart position and speed, sway angle and rate), the
// CiA 402 state of the simulated drive, the frames on the bus, and the physics of a pendulum at
// rest (amplitude sqrt(theta^2 + (theta_dot / omega)^2) with omega = sqrt(g / l)).
//
// Each test prints one FAULT-ROW line with the reaction time (injection to the daemon's reaction,
// in crane-sim time), the stop distance (from the injection, or from the release where the
// operator ends the motion, to rest) and the residual sway amplitude at rest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/core/supervisor.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "tests/common/lockstep_events.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

namespace cia402 = drivers::cia402;
using core::EventKind;
using core::SupervisorState;
using crane_sim::FaultInjection;
using crane_sim::FaultKind;
using crane_sim::LockstepHooks;
using crane_sim::LockstepOptions;
using crane_sim::LockstepResult;
using crane_sim::SimDevice;

constexpr double kRadToDeg = 57.29577951308232;
constexpr double kOmega = 2.557;    // sqrt(9.81 / 1.5) of the paper's crane
constexpr double kInjectS = 4.0;    // the cart has run at 1 m/s for about 2 s
constexpr double kReleaseS = 10.0;  // the operator's button

// The paper's crane and controller, one forward press from 1 s to kReleaseS, no disturbance.
LockstepOptions base_options(double duration_s = 20.0) {
  LockstepOptions o;
  o.controller = scenario::paper_scenario().controller;
  o.scheme = control::SchemeKind::kMpcPid;
  o.sim.disturbances.clear();
  o.sim.buttons = {{true, 1.0, kReleaseS}};
  o.duration_s = duration_s;
  return o;
}

FaultInjection fault(SimDevice device, FaultKind kind, double at_s = kInjectS,
                     double until_s = std::numeric_limits<double>::infinity()) {
  FaultInjection f;
  f.device = device;
  f.kind = kind;
  f.at_s = at_s;
  f.until_s = until_s;
  return f;
}

double amplitude_rad(const ctl::TraceRow& r) {
  return std::hypot(r.theta_rad, r.theta_dot_radps / kOmega);
}

// Index of the first trace row at or after t.
std::size_t row_at(const LockstepResult& r, double t) {
  for (std::size_t i = 0; i < r.trace.size(); ++i) {
    if (r.trace[i].t_s >= t) return i;
  }
  return r.trace.empty() ? 0 : r.trace.size() - 1;
}

// From `from_s` on: the first time the cart is at rest for good (|v| < 5 mm/s to the end).
std::optional<double> rest_time(const LockstepResult& r, double from_s) {
  std::optional<double> since;
  for (std::size_t i = row_at(r, from_s); i < r.trace.size(); ++i) {
    if (std::abs(r.trace[i].cart_vel_mps) < 0.005) {
      if (!since) since = r.trace[i].t_s;
    } else {
      since.reset();
    }
  }
  return since;
}

struct StopFigures {
  double distance_m = NAN;
  double residual_deg = NAN;  // largest amplitude over the last second of the run
  bool at_rest = false;
};

// The stop that begins at from_s (the injection or the release): the distance the cart still
// travels, and the sway left once it is at rest.
StopFigures stop_figures(const LockstepResult& r, double from_s) {
  StopFigures s;
  if (r.trace.empty()) return s;
  const std::optional<double> rest = rest_time(r, from_s);
  s.at_rest = rest.has_value();
  s.distance_m = std::abs(r.trace.back().cart_pos_m - r.trace[row_at(r, from_s)].cart_pos_m);
  double worst = 0.0;
  for (std::size_t i = row_at(r, r.trace.back().t_s - 1.0); i < r.trace.size(); ++i) {
    worst = std::max(worst, amplitude_rad(r.trace[i]));
  }
  s.residual_deg = worst * kRadToDeg;
  return s;
}

// The same for a run that goes on after the stop (a second press): only the trace before until_s.
StopFigures stop_figures_before(const LockstepResult& r, double from_s, double until_s) {
  LockstepResult cut = r;
  cut.trace.resize(row_at(r, until_s));
  return stop_figures(cut, from_s);
}

double amplitude_deg_at(const LockstepResult& r, double t) {
  return amplitude_rad(r.trace[row_at(r, t)]) * kRadToDeg;
}

using test::entered;
using test::event_of;
using test::first_event;

void print_row(const char* row, std::optional<double> reaction_s, const StopFigures& s) {
  char reaction[32] = "-";
  if (reaction_s) std::snprintf(reaction, sizeof reaction, "%.0f", *reaction_s * 1e3);
  std::printf("FAULT-ROW %s: reaction %s ms, stop distance %.3f m, residual sway %.2f deg\n", row,
              reaction, s.distance_m, s.residual_deg);
}

// The speed the cart holds before the injection (the press has settled).
void expect_running_at_injection(const LockstepResult& r) {
  ASSERT_TRUE(r.commissioned);
  ASSERT_FALSE(r.trace.empty());
  EXPECT_NEAR(r.trace[row_at(r, kInjectS - 0.01)].cart_vel_mps, 1.0, 0.05);
}

// ---- drive ----------------------------------------------------------------------------------

// The reason of the drive-feedback fault (RtCycle::check_drive_feedback).
constexpr const char* kFeedbackLost =
    "drive feedback lost (no TPDO1 for safety.drive_feedback_stale_s and as many SYNCs)";

// The cart's highest real speed from `from_s` on (the trace's rows).
double peak_speed_from(const LockstepResult& r, double from_s) {
  double peak = 0.0;
  for (std::size_t i = row_at(r, from_s); i < r.trace.size(); ++i) {
    peak = std::max(peak, std::abs(r.trace[i].cart_vel_mps));
  }
  return peak;
}

// The first heartbeat timeout of node 1 (the drive), in crane-sim time.
std::optional<double> drive_heartbeat_timeout(const LockstepResult& r) {
  return first_event(r, [](const core::CoreEvent& e) {
    return e.kind == EventKind::kHeartbeat && e.node == 1 &&
           e.code == static_cast<std::uint32_t>(drivers::canopen::HeartbeatEventKind::kTimeout);
  });
}

// A cut drive cable: nothing from the drive and nothing to it. The loop faults on the missing
// TPDO1 (safety.drive_feedback_stale_s, 20 ms, and as many SYNCs) long before the heartbeat
// consumer (250 ms) notices; its quick stop cannot reach the drive, which stops by itself on
// the master heartbeat it no longer hears.
TEST(FaultReactions, DriveHeartbeatLostIsAFaultAndTheDriveStopsByItself) {
  LockstepOptions o = base_options();
  o.sim.faults = {fault(SimDevice::kDrive, FaultKind::kDisconnected)};
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_fault = entered(r, SupervisorState::kFault, kFeedbackLost);
  ASSERT_TRUE(t_fault.has_value());
  // The last TPDO1 answered the SYNC before the cut: stale once 20 ms and 20 SYNCs passed.
  EXPECT_GE(*t_fault - kInjectS, 0.020);
  EXPECT_LE(*t_fault - kInjectS, 0.020 + 0.003);
  // The heartbeat consumer still reports its timeout (250 ms after the last heartbeat, which
  // comes every 100 ms).
  const std::optional<double> t_timeout = drive_heartbeat_timeout(r);
  ASSERT_TRUE(t_timeout.has_value());
  EXPECT_GE(*t_timeout - kInjectS, 0.15 - 0.002);
  EXPECT_LE(*t_timeout - kInjectS, 0.25 + 0.002);
  EXPECT_EQ(r.final_state, SupervisorState::kFault);
  // The drive, cut off from the master's heartbeat (0x1016, 250 ms), left Operation enabled by
  // itself and the cart stopped: 150 N of friction on 59.4 kg takes 1 m/s away in about 0.4 s.
  const StopFigures s = stop_figures(r, kInjectS);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 0.25 + 0.25 + 0.5);  // detection + the drive's consumer time + coasting
  EXPECT_LE(peak_speed_from(r, kInjectS), 1.02);
  print_row("drive heartbeat lost (cable cut)", *t_fault - kInjectS, s);
}

// The drive's transmitter dead while it still obeys RPDO1 (soak seed 62): no TPDO and no
// heartbeat from it. Before the drive-feedback fault the loop drove 250 ms on its prediction
// alone, which the stiff velocity loop turned into force, until the heartbeat consumer noticed:
// the soak saw 1.0 -> 1.34 m/s. Now the loop faults 20 ms after the last TPDO1, and its quick
// stop reaches the drive, which still listens.
TEST(FaultReactions, DriveSilentWhileDrivingFaultsOnTheLostFeedbackAndQuickStops) {
  LockstepOptions o = base_options();
  o.sim.faults = {fault(SimDevice::kDrive, FaultKind::kSilent)};
  std::vector<std::pair<double, std::uint16_t>> controlwords;
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& sender, double t) {
    if (sender == "daemon" && f.id == 0x201 && t >= kInjectS) {
      controlwords.emplace_back(t, static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8)));
    }
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  // No over-speed on the way (the cart ran at 1.0 m/s; without the feedback fault it reached
  // 1.055 m/s here before the heartbeat fault, 1.34 m/s in the soak).
  EXPECT_LE(peak_speed_from(r, kInjectS), 1.02);
  const std::optional<double> t_fault = entered(r, SupervisorState::kFault, kFeedbackLost);
  ASSERT_TRUE(t_fault.has_value());
  EXPECT_GE(*t_fault - kInjectS, 0.020);
  EXPECT_LE(*t_fault - kInjectS, 0.020 + 0.003);
  // The quick stop goes out on the fault's own tick (CiA 402 controlword 0x0002).
  const auto quick_stop = std::find_if(controlwords.begin(), controlwords.end(), [](const auto& c) {
    return c.second == cia402::controlword::kQuickStop;
  });
  ASSERT_NE(quick_stop, controlwords.end());
  EXPECT_LE(quick_stop->first - *t_fault, 0.002);
  // A short stop: the drive's quick-stop ramp, not coasting.
  const StopFigures s = stop_figures(r, kInjectS);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 0.6);
  print_row("drive silent, still obeying RPDO1", *t_fault - kInjectS, s);
}

// A cut drive cable, mended after 1 s: the drive's consumer of the master's heartbeat (0x1016,
// 250 ms) expired meanwhile, so it faulted and dropped to pre-operational (CiA 301 0x1029) and
// sends no PDOs. Its heartbeat comes back saying so; the master starts it (NMT start), its PDOs
// flow again, and the operator's fault reset is accepted: the next press drives.
TEST(FaultReactions, DriveCableCutAndMendedIsResetByTheOperatorAndDrivesAgain) {
  LockstepOptions o = base_options(18.0);
  o.sim.buttons = {{true, 1.0, 6.0}, {true, 10.0, 14.0}};
  o.sim.faults = {fault(SimDevice::kDrive, FaultKind::kDisconnected, kInjectS, kInjectS + 1.0)};
  std::optional<std::uint8_t> drive_nmt_at_reset;
  o.before_tick = [&](double t, LockstepHooks& h) {
    // The operator resets 1 s after the cable is back, and again each second while refused.
    for (double at = kInjectS + 2.0; at < 9.5; at += 1.0) {
      if (t >= at && t < at + 0.0005 && h.supervisor.state() == SupervisorState::kFault) {
        if (!drive_nmt_at_reset) drive_nmt_at_reset = h.cycle.health().drive_heartbeat.nmt_state;
        h.cycle.request_fault_reset();
      }
    }
  };
  std::vector<std::uint8_t> nmt_starts_to;  // the node byte of every NMT start after the cut
  std::optional<double> first_start_s;
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& sender, double t) {
    if (sender == "daemon" && f.id == 0x000 && f.len == 2 && f.data[0] == 0x01 && t > kInjectS) {
      nmt_starts_to.push_back(f.data[1]);  // CiA 301: 0x000 [0x01 start, node]
      if (!first_start_s) first_start_s = t;
    }
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_fault = entered(r, SupervisorState::kFault, kFeedbackLost);
  ASSERT_TRUE(t_fault.has_value());
  ASSERT_TRUE(drive_heartbeat_timeout(r).has_value());
  // The master started the drive (node 1) when its heartbeat came back pre-operational, before
  // any reset (the first reset's own NMT start to all, node 0, comes after).
  EXPECT_FALSE(nmt_starts_to.empty());
  if (!nmt_starts_to.empty()) {
    EXPECT_EQ(nmt_starts_to.front(), 1);
  }
  ASSERT_TRUE(drive_nmt_at_reset.has_value());
  EXPECT_EQ(*drive_nmt_at_reset, 0x05) << "the drive is operational again by the first reset";
  const std::optional<double> t_reset =
      event_of(r, EventKind::kFaultReset, "accepted: enabling the drive again");
  ASSERT_TRUE(t_reset.has_value()) << r.health.last_fault_reset;
  EXPECT_NEAR(*t_reset, kInjectS + 2.0, 0.002) << "the first reset is accepted";
  EXPECT_EQ(r.health.fault_resets_refused, 0u) << r.health.last_fault_reset;
  EXPECT_EQ(r.health.drive_heartbeat.nmt_state, 0x05);
  // The second press drives the cart again; the run ends out of fault.
  EXPECT_EQ(r.trace[row_at(r, 12.0)].w_mps, 1.0);
  EXPECT_GT(r.trace[row_at(r, 13.0)].cart_vel_mps, 0.9);
  EXPECT_NE(r.final_state, SupervisorState::kFault);
  // The drive stopped by itself on its lost master heartbeat: at rest before the reset.
  const StopFigures first_stop = stop_figures_before(r, kInjectS, kInjectS + 2.0);
  EXPECT_TRUE(first_stop.at_rest);
  std::printf(
      "FAULT-ROW drive cable cut 1 s and mended: NMT start %.0f ms after the cable is "
      "back, speed 3 s into the next press %.3f m/s\n",
      (*first_start_s - (kInjectS + 1.0)) * 1e3, r.trace[row_at(r, 13.0)].cart_vel_mps);
  print_row("drive cable cut 1 s", *t_fault - kInjectS, first_stop);
}

TEST(FaultReactions, DriveEmcyIsAFaultWithItsCodeAndOnlyTheOperatorResetsIt) {
  LockstepOptions o = base_options(22.0);
  FaultInjection emcy = fault(SimDevice::kDrive, FaultKind::kEmcy);
  emcy.emcy_code = 0x2310;  // CiA 301: continuous over-current
  o.sim.faults = {emcy};
  o.sim.buttons = {{true, 1.0, 13.0}, {true, 15.0, 18.0}};
  bool refused_while_running = false;
  o.before_tick = [&](double t, LockstepHooks& h) {
    if (t >= 3.0 && t < 3.0005) h.cycle.request_fault_reset();  // nothing to reset yet
    if (t >= 3.05 && t < 3.0505) {
      refused_while_running = h.cycle.health().fault_resets_refused == 1;
    }
    if (t >= 12.0 && t < 12.0005) h.cycle.request_fault_reset();
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  EXPECT_TRUE(refused_while_running);
  const std::optional<double> t_fault = entered(r, SupervisorState::kFault, "EMCY from the drive");
  ASSERT_TRUE(t_fault.has_value());
  EXPECT_LE(*t_fault - kInjectS, 0.003);  // the frame after the next SYNC
  bool logged = false;
  for (const core::CoreEvent& e : r.events) {
    if (e.kind == EventKind::kEmcy && e.code == 0x2310) {
      logged = std::string(e.reason).find("current") != std::string::npos;
    }
  }
  EXPECT_TRUE(logged) << "the EMCY event carries the code and its CiA 301 text";
  // Faulted until the operator's reset at 12 s, then Ready again through the enable sequence.
  const std::optional<double> t_reset =
      event_of(r, EventKind::kFaultReset, "accepted: enabling the drive again");
  ASSERT_TRUE(t_reset.has_value());
  EXPECT_NEAR(*t_reset, 12.0, 0.002);
  EXPECT_EQ(r.health.fault_resets_accepted, 1u);
  EXPECT_EQ(r.health.last_emcy_code, 0x2310);
  // The button held through the reset (until 13 s) did not restart the cart; the new press did.
  for (double t = 12.01; t < 13.0; t += 0.1) EXPECT_EQ(r.trace[row_at(r, t)].w_mps, 0.0) << t;
  EXPECT_EQ(r.trace[row_at(r, 16.0)].w_mps, 1.0);
  EXPECT_GT(r.trace[row_at(r, 17.0)].cart_vel_mps, 0.9);
  EXPECT_NE(r.final_state, SupervisorState::kFault);
  const StopFigures first_stop = stop_figures_before(r, kInjectS, 11.9);
  EXPECT_TRUE(first_stop.at_rest);
  EXPECT_LT(first_stop.distance_m, 0.6);  // the drive's fault reaction: coast on 150 N friction
  print_row("drive EMCY / CiA 402 fault", *t_fault - kInjectS, first_stop);
}

// A fault reset while something pushes the free (faulted) cart faster than the speed guard allows:
// refused, naming why, since the drive enabled then would trip the guard a few milliseconds later
// (the 60-minute soak saw a reset accepted at 2.7 m/s and the guard's fault 6 ms after it). Once
// the cart has slowed, the same reset is accepted. Truth: crane-sim's cart speed at the reset.
TEST(FaultReactions, FaultResetIsRefusedWhileThePushedCartIsBeyondTheSpeedLimit) {
  LockstepOptions o = base_options(14.0);
  FaultInjection emcy = fault(SimDevice::kDrive, FaultKind::kEmcy);
  emcy.emcy_code = 0x2310;
  o.sim.faults = {emcy};
  o.sim.buttons = {{true, 1.0, 4.5}};
  o.sim.disturbances = {{5.0, 5.3, 600.0}};  // (600 - 150 N friction) / 48 kg for 0.3 s
  double speed_at_refusal = 0.0, speed_at_acceptance = 0.0;
  std::uint64_t refused = 0;
  o.before_tick = [&](double t, LockstepHooks& h) {
    if (t >= 5.35 && t < 5.3505) h.cycle.request_fault_reset();
    if (t >= 5.36 && t < 5.3605) refused = h.cycle.health().fault_resets_refused;
    if (t >= 12.0 && t < 12.0005) h.cycle.request_fault_reset();
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  speed_at_refusal = std::abs(r.trace[row_at(r, 5.35)].cart_vel_mps);
  speed_at_acceptance = std::abs(r.trace[row_at(r, 12.0)].cart_vel_mps);
  std::printf("pushed free cart: %.2f m/s at the refused reset, %.3f m/s at the accepted one\n",
              speed_at_refusal, speed_at_acceptance);
  EXPECT_GT(speed_at_refusal, 1.3 + 0.5);  // well beyond the paper's 1.2 m/s + 0.1 margin
  EXPECT_EQ(refused, 1u);
  EXPECT_TRUE(event_of(r, EventKind::kFaultReset,
                       "the cart runs faster than the speed limit (pushed or coasting): reset "
                       "once it has slowed (the drive needs safety.overspeed_margin_mps to take "
                       "it over)")
                  .has_value());
  EXPECT_FALSE(entered(r, SupervisorState::kFault,
                       "cart over speed (velocity actual beyond the limit + "
                       "safety.overspeed_margin_mps)")
                   .has_value());
  const std::optional<double> t_reset =
      event_of(r, EventKind::kFaultReset, "accepted: enabling the drive again");
  ASSERT_TRUE(t_reset.has_value());
  EXPECT_NEAR(*t_reset, 12.0, 0.002);
  EXPECT_LT(speed_at_acceptance, 0.01);
  EXPECT_EQ(r.health.fault_resets_accepted, 1u);
  EXPECT_EQ(r.health.fault_resets_refused, 1u);
}

// A reset just under limit + margin while a push goes on: until the drive is in Operation enabled
// again nothing holds the cart, and the enable takes ticks. The 60-minute soak (seed 63) saw a
// reset accepted at 1.279 m/s under a 277 N push take the cart to 1.304 m/s in the 15 ms of the
// enable, beyond the 1.2 + 0.1 m/s the guard allows. A reset now waits for the speed limit itself
// (SpeedGuard::too_fast_to_reset): an operator who asks every 10 ms from the moment the pushed
// free cart passes 1.22 m/s (1.2 + 0.02) is refused until it has coasted back below 1.2 m/s, and
// no tick after the enable sees the cart beyond 1.3 m/s. Truth: crane-sim's cart speed.
TEST(FaultReactions, AResetUnderAPushWaitsForTheSpeedLimitSoTheEnableStaysInTheMargin) {
  LockstepOptions o = base_options(12.0);
  FaultInjection emcy = fault(SimDevice::kDrive, FaultKind::kEmcy);
  emcy.emcy_code = 0x2310;
  o.sim.faults = {emcy};
  o.sim.buttons = {{true, 1.0, 4.5}};
  o.sim.disturbances = {{5.0, 5.5, 600.0}};  // (600 - 150 N friction) / 59.4 kg: 7.6 m/s^2
  bool asking = false;
  double last_ask_s = -1.0;
  o.before_tick = [&](double t, LockstepHooks& h) {
    const double v = std::abs(h.sim.plant_state().cart_vel_mps);
    if (t > 5.0 && v > 1.22) asking = true;
    const bool in_fault = h.supervisor.state() == SupervisorState::kFault;
    if (asking && in_fault && t - last_ask_s >= 0.01) {
      h.cycle.request_fault_reset();
      last_ask_s = t;
    }
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  const std::optional<double> t_accept =
      event_of(r, EventKind::kFaultReset, "accepted: enabling the drive again");
  ASSERT_TRUE(t_accept.has_value());
  const double speed_at_acceptance = std::abs(r.trace[row_at(r, *t_accept)].cart_vel_mps);
  EXPECT_LE(speed_at_acceptance, 1.2 + 0.005) << "accepted at " << *t_accept << " s";
  EXPECT_GE(r.health.fault_resets_refused, 1u);
  double peak_after = 0.0;
  for (std::size_t k = row_at(r, *t_accept); k < r.trace.size(); ++k) {
    peak_after = std::max(peak_after, std::abs(r.trace[k].cart_vel_mps));
  }
  EXPECT_LE(peak_after, 1.2 + 0.1);
  std::printf(
      "pushed free cart: reset accepted at %.3f s at %.3f m/s after %llu refusals; peak "
      "%.3f m/s from then on\n",
      *t_accept, speed_at_acceptance,
      static_cast<unsigned long long>(r.health.fault_resets_refused), peak_after);
}

// A fault of the daemon itself while the drive and the sensors still work (the overrun burst of
// DaemonThreads): a controlled stop with anti-sway first, then the fault, latched.
TEST(FaultReactions, OverrunBurstFaultStopsWithAntiSwayThenLatches) {
  LockstepOptions o = base_options();
  o.before_tick = [](double t, LockstepHooks& h) {
    if (t >= kInjectS && t < kInjectS + 0.0005) {
      h.supervisor.fault_after_stop(h.now_ns, "too many loop overruns");
    }
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_stop =
      entered(r, SupervisorState::kStopping, "too many loop overruns");
  ASSERT_TRUE(t_stop.has_value());
  EXPECT_LE(*t_stop - kInjectS, 0.002);
  EXPECT_TRUE(entered(r, SupervisorState::kFault, "too many loop overruns").has_value());
  EXPECT_EQ(r.final_state, SupervisorState::kFault);
  EXPECT_EQ(cia402::decode_state(r.final_statusword), cia402::State::kSwitchOnDisabled);
  const StopFigures s = stop_figures(r, kInjectS);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 0.8);
  EXPECT_LT(s.residual_deg, 3.5);
  print_row("RT loop overrun burst (controlled stop, then fault)", *t_stop - kInjectS, s);
}

// Any other fault while the drive still shows Operation enabled: the drive's CiA 402 quick stop
// ramps the cart down (on its quick-stop deceleration, without anti-sway), then voltage is
// disabled.
TEST(FaultReactions, FaultWithTheDriveEnabledQuickStopsThenDisables) {
  LockstepOptions o = base_options();
  o.before_tick = [](double t, LockstepHooks& h) {
    if (t >= kInjectS && t < kInjectS + 0.0005) h.supervisor.fault(h.now_ns, "an injected fault");
  };
  std::vector<std::pair<double, std::uint16_t>> controlwords;
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& sender, double t) {
    if (sender == "daemon" && f.id == 0x201 && t >= kInjectS) {
      controlwords.emplace_back(t, static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8)));
    }
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  ASSERT_FALSE(controlwords.empty());
  EXPECT_EQ(controlwords.front().second, cia402::controlword::kQuickStop);
  EXPECT_EQ(controlwords.back().second, cia402::controlword::kDisableVoltage);
  EXPECT_EQ(r.final_state, SupervisorState::kFault);
  EXPECT_EQ(cia402::decode_state(r.final_statusword), cia402::State::kSwitchOnDisabled);
  const StopFigures s = stop_figures(r, kInjectS);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 0.6);
  // Reaction: the first RPDO1 after the injection that carries the quick stop.
  print_row("fault with the drive still enabled (quick stop)",
            controlwords.front().first - kInjectS, s);
}

// ---- inclinometer ---------------------------------------------------------------------------

struct InclinometerCase {
  FaultKind kind;
  const char* reason;  // the loop's reason (degraded / stop)
  const char* row;
};

class InclinometerFault : public ::testing::TestWithParam<InclinometerCase> {};

// Default reaction (zv_open_loop): the operator keeps driving on the open-loop fallback; the stop
// after the release adds no sway of its own: what is left is what swung when the sensor failed.
TEST_P(InclinometerFault, DefaultFinishesTheMotionOnTheOpenLoopFallback) {
  const InclinometerCase c = GetParam();
  LockstepOptions o = base_options();
  o.sim.faults = {fault(SimDevice::kInclinometer, c.kind)};
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_degraded = event_of(r, EventKind::kDegraded, c.reason);
  ASSERT_TRUE(t_degraded.has_value()) << c.reason;
  EXPECT_TRUE(r.health.degraded);
  EXPECT_STREQ(r.health.degraded_reason, c.reason);
  EXPECT_TRUE(r.health.inclinometer_failed);
  // No stop: the operator finished the motion, the cart came to rest, the drive stays enabled.
  EXPECT_FALSE(entered(r, SupervisorState::kStopping).has_value());
  EXPECT_EQ(r.final_state, SupervisorState::kReady);
  EXPECT_GT(r.counters.degraded_ticks, 5000u);
  EXPECT_EQ(r.counters.nonfinite_caught, 0u);
  const StopFigures s = stop_figures(r, kReleaseS);
  EXPECT_TRUE(s.at_rest);
  // Ramp (1.5 m/s^2) plus the ZV delay of half a period: 1 m/s * (0.67 s / 2 + 1.23 s).
  EXPECT_LT(s.distance_m, 1.7);
  // The fallback cancels the sway its own stop would cause; the sway present when the sensor
  // failed stays (damping is slow), so the limit is that sway plus a margin.
  const double sway_at_failure_deg = amplitude_deg_at(r, *t_degraded);
  EXPECT_LT(s.residual_deg, sway_at_failure_deg + 1.0) << "sway at failure " << sway_at_failure_deg;
  EXPECT_LT(s.residual_deg, 5.0);
  // Frozen is seen only once the cart accelerates (here: the release), so its reaction is
  // counted from there.
  const double from = c.kind == FaultKind::kFrozenSensor ? kReleaseS : kInjectS;
  EXPECT_GE(*t_degraded, from);
  print_row(c.row, *t_degraded - from, s);
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, InclinometerFault,
    ::testing::Values(
        InclinometerCase{FaultKind::kSilent, "inclinometer stale (no slope PDO in time)",
                         "inclinometer silent (zv_open_loop)"},
        InclinometerCase{FaultKind::kFrozenSensor,
                         "inclinometer frozen (value unchanged while the cart accelerates)",
                         "inclinometer frozen (zv_open_loop)"},
        InclinometerCase{FaultKind::kOutOfRange, "inclinometer out of range",
                         "inclinometer out of range (zv_open_loop)"}),
    [](const ::testing::TestParamInfo<InclinometerCase>& i) {
      return std::string(crane_sim::to_string(i.param.kind)) == "out_of_range"
                 ? std::string("OutOfRange")
             : i.param.kind == FaultKind::kSilent ? std::string("Silent")
                                                  : std::string("Frozen");
    });

TEST(FaultReactions, InclinometerSilentWithControlledStopStopsOnTheFallbackAndDisables) {
  LockstepOptions o = base_options();
  o.safety.inclinometer_fault_stops = true;
  o.sim.faults = {fault(SimDevice::kInclinometer, FaultKind::kSilent)};
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_stop =
      entered(r, SupervisorState::kStopping, "inclinometer stale (no slope PDO in time)");
  ASSERT_TRUE(t_stop.has_value());
  EXPECT_LE(*t_stop - kInjectS, 0.02 + 0.003);  // stale after 20 ms
  EXPECT_TRUE(r.health.degraded);
  EXPECT_EQ(r.final_state, SupervisorState::kStopped);
  const StopFigures s = stop_figures(r, kInjectS);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 1.7);
  const double sway_at_failure_deg = amplitude_deg_at(r, *t_stop);
  EXPECT_LT(s.residual_deg, sway_at_failure_deg + 1.0) << "sway at failure " << sway_at_failure_deg;
  print_row("inclinometer silent (controlled_stop)", *t_stop - kInjectS, s);
}

// The inclinometer silent for 0.5 s while the cart runs: degraded (the open-loop fallback
// finishes the motion). Back and at rest in ready, the operator's fault reset gives the axis its
// sway feedback back (drive left enabled), and the next press runs closed loop: the stop after
// it leaves the scheme's small residual sway, not the sway the fallback left.
TEST(FaultReactions, InclinometerBackAtRestInReadyIsResetToClosedLoop) {
  LockstepOptions o = base_options(26.0);
  o.sim.buttons = {{true, 1.0, kReleaseS}, {true, 16.0, 20.0}};
  o.sim.faults = {fault(SimDevice::kInclinometer, FaultKind::kSilent, kInjectS, kInjectS + 0.5)};
  constexpr double kMovingResetS = 6.0, kResetS = 14.0;
  std::optional<SupervisorState> state_at_reset, state_at_moving_reset;
  bool degraded_before_reset = false, degraded_after_reset = true;
  std::uint64_t degraded_ticks_at_reset = 0;
  std::optional<std::uint32_t> enable_transitions_at_reset;
  o.before_tick = [&](double t, LockstepHooks& h) {
    if (t >= kMovingResetS && t < kMovingResetS + 0.0005) {
      state_at_moving_reset = h.supervisor.state();
      h.cycle.request_fault_reset();  // the cart is moving: refused
    }
    if (t >= kResetS && t < kResetS + 0.0005) {
      state_at_reset = h.supervisor.state();
      degraded_before_reset = h.cycle.health().degraded;
      h.cycle.request_fault_reset();
    }
    if (t >= kResetS + 0.01 && t < kResetS + 0.0105) {
      const core::CycleHealth health = h.cycle.health();
      degraded_after_reset = health.degraded;
      degraded_ticks_at_reset = h.cycle.counters().degraded_ticks;
    }
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  ASSERT_TRUE(event_of(r, EventKind::kDegraded, "inclinometer stale (no slope PDO in time)"));
  ASSERT_EQ(state_at_moving_reset, SupervisorState::kOperating);
  ASSERT_EQ(state_at_reset, SupervisorState::kReady);
  EXPECT_TRUE(degraded_before_reset) << "latched for the rest of the run until the reset";
  const std::optional<double> t_refused = event_of(
      r, EventKind::kFaultReset,
      "the crane is not at rest in ready: reset the inclinometer once the cart has stopped (no "
      "switch from the open-loop fallback to closed loop in motion)");
  EXPECT_TRUE(t_refused.has_value());
  if (t_refused) {
    EXPECT_NEAR(*t_refused, kMovingResetS, 0.002);
  }
  const std::optional<double> t_reset = event_of(
      r, EventKind::kFaultReset, "accepted: the inclinometer is healthy again: sway feedback back");
  ASSERT_TRUE(t_reset.has_value()) << r.health.last_fault_reset;
  EXPECT_NEAR(*t_reset, kResetS, 0.002);
  EXPECT_FALSE(degraded_after_reset);
  EXPECT_FALSE(r.health.degraded);
  EXPECT_FALSE(r.health.inclinometer_failed);
  EXPECT_EQ(r.health.fault_resets_accepted, 1u);
  EXPECT_EQ(r.health.fault_resets_refused, 1u);
  // The drive was not disabled and re-enabled: the supervisor never left ready/operating after
  // the reset (no commissioning, stop or fault).
  for (const core::CoreEvent& e : r.events) {
    if ((e.kind != EventKind::kStateChange && e.kind != EventKind::kFault) || e.from == e.to ||
        r.sim_time_at(e.time_ns) < kResetS) {
      continue;
    }
    EXPECT_TRUE(e.to == static_cast<std::uint8_t>(SupervisorState::kOperating) ||
                e.to == static_cast<std::uint8_t>(SupervisorState::kReady))
        << "entered " << to_string(static_cast<SupervisorState>(e.to)) << " at "
        << r.sim_time_at(e.time_ns);
  }
  // The second press runs closed loop: no tick on the fallback after the reset.
  EXPECT_EQ(r.counters.degraded_ticks, degraded_ticks_at_reset);
  EXPECT_GT(r.trace[row_at(r, 19.0)].cart_vel_mps, 0.9);
  // The same 4 s press from rest on a run that never degraded (the closed loop's own stop): the
  // sway the second stop leaves, 6 s after its release, is that run's (the fallback's ZV stop
  // would leave only what swung before it, ~0.1 deg here).
  LockstepOptions ref = base_options(11.0);
  ref.sim.buttons = {{true, 1.0, 5.0}};
  const LockstepResult closed = crane_sim::run_lockstep(ref);
  ASSERT_EQ(closed.counters.degraded_ticks, 0u);
  const StopFigures expected = stop_figures(closed, 5.0);
  const StopFigures s = stop_figures(r, 20.0);
  const StopFigures degraded_stop = stop_figures_before(r, kReleaseS, kResetS);
  EXPECT_NEAR(s.residual_deg, expected.residual_deg, std::max(0.05, 0.1 * expected.residual_deg))
      << "the fallback's stop left " << degraded_stop.residual_deg << " deg";
  EXPECT_NEAR(s.distance_m, expected.distance_m, 0.03);
  std::printf(
      "FAULT-ROW inclinometer silent 0.5 s, reset in ready: residual sway after the "
      "degraded stop %.2f deg; after the closed-loop stop %.2f deg, stop distance %.3f m "
      "(never-degraded run: %.2f deg, %.3f m)\n",
      degraded_stop.residual_deg, s.residual_deg, s.distance_m, expected.residual_deg,
      expected.distance_m);
}

// ---- I/O module and buttons -----------------------------------------------------------------

TEST(FaultReactions, IoModuleLostReadsButtonsReleasedAndTheCartStopsWithoutSway) {
  LockstepOptions o = base_options();
  // The module is gone from 4 s to 6 s; the operator holds the button until 10 s and presses
  // again from 12 s to 14 s.
  o.sim.faults = {fault(SimDevice::kIo, FaultKind::kDisconnected, kInjectS, 6.0)};
  o.sim.buttons = {{true, 1.0, kReleaseS}, {true, 12.0, 14.0}};
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_lost = event_of(r, EventKind::kButtonsLost);
  ASSERT_TRUE(t_lost.has_value());
  // The module's PDOs stop at once: stale after 100 ms, before its heartbeat times out (250 ms).
  EXPECT_LE(*t_lost - kInjectS, 0.1 + 0.005);
  EXPECT_EQ(r.trace[row_at(r, *t_lost + 0.002)].w_mps, 0.0);
  // A normal stop, not a fault: back to ready; the button held after the module came back does
  // not restart the cart, the new press does.
  EXPECT_FALSE(entered(r, SupervisorState::kStopping).has_value());
  EXPECT_FALSE(entered(r, SupervisorState::kFault).has_value());
  for (double t = 6.5; t < kReleaseS; t += 0.25) EXPECT_EQ(r.trace[row_at(r, t)].w_mps, 0.0) << t;
  EXPECT_EQ(r.trace[row_at(r, 13.0)].w_mps, 1.0);
  const StopFigures s = stop_figures_before(r, kInjectS, 11.9);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 0.8);    // the anti-sway stop of the scheme (0.53 m in section V)
  EXPECT_LT(s.residual_deg, 3.5);  // what the paper's tuning leaves after a release (2.9 deg)
  print_row("I/O module lost", *t_lost - kInjectS, s);
}

TEST(FaultReactions, BothButtonsAtOnceReadAsReleasedUntilBothAreLetGo) {
  LockstepOptions o = base_options();
  // Forward held 1..10 s; backward pressed as well 4..5 s; forward again alone 12..14 s.
  o.sim.buttons = {{true, 1.0, kReleaseS}, {false, kInjectS, 5.0}, {true, 12.0, 14.0}};
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_both =
      event_of(r, EventKind::kButtonsLost, "both buttons pressed at once: read as released");
  ASSERT_TRUE(t_both.has_value());
  EXPECT_LE(*t_both - kInjectS, 0.005);  // debounce: 3 PDOs
  // Letting go of one button does not restart the cart with the other still held.
  for (double t = *t_both + 0.002; t < kReleaseS; t += 0.25) {
    EXPECT_EQ(r.trace[row_at(r, t)].w_mps, 0.0) << t;
  }
  EXPECT_EQ(r.trace[row_at(r, 13.0)].w_mps, 1.0);
  const StopFigures s = stop_figures_before(r, kInjectS, 11.9);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 0.8);
  EXPECT_LT(s.residual_deg, 3.5);
  print_row("both buttons at once", *t_both - kInjectS, s);
}

// ---- CAN bus --------------------------------------------------------------------------------

TEST(FaultReactions, ErrorPassiveWithTrafficIsAControlledStop) {
  LockstepOptions o = base_options();
  o.before_tick = [](double t, LockstepHooks& h) {
    if (t >= kInjectS && t < kInjectS + 0.0005)
      h.daemon_endpoint.inject_state(drivers::BusState::kErrorPassive);
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_stop = entered(r, SupervisorState::kStopping);
  ASSERT_TRUE(t_stop.has_value());
  EXPECT_LE(*t_stop - kInjectS, 0.002);
  EXPECT_EQ(r.final_state, SupervisorState::kStopped);
  const StopFigures s = stop_figures(r, kInjectS);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 0.8);
  EXPECT_LT(s.residual_deg, 3.5);
  print_row("CAN error-passive (bus carries frames)", *t_stop - kInjectS, s);
}

// In lockstep crane-sim's time stands still while no SYNC reaches it, so this test counts loop
// ticks (1 ms of daemon time each); the drive's own timers run on daemon time.
TEST(FaultReactions, BusOffIsAFaultRecoveredWithBackOffThenTheOperatorResets) {
  LockstepOptions o = base_options(22.0);
  o.sim.buttons = {{true, 1.0, kReleaseS}, {true, 15.0, 18.0}};
  std::optional<std::uint64_t> off_tick;
  o.before_tick = [&](double t, LockstepHooks& h) {
    if (!off_tick && t >= kInjectS) {
      off_tick = h.tick;
      h.daemon_endpoint.inject_state(drivers::BusState::kBusOff);
      h.daemon_endpoint.inject_send_result(drivers::SendResult::kBusOff);  // nothing goes out
    }
    if (off_tick && h.tick == *off_tick + 3000) {  // the bus is back after 3 s
      h.daemon_endpoint.set_recovery_succeeds(true);
      h.daemon_endpoint.inject_send_result(std::nullopt);
    }
    if (off_tick && h.tick == *off_tick + 5000) h.cycle.request_fault_reset();
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  ASSERT_TRUE(off_tick.has_value());
  const std::int64_t off_ns = r.tick0_ns + static_cast<std::int64_t>(*off_tick) * 1'000'000;
  std::optional<std::int64_t> fault_ns, recovered_ns;
  std::vector<std::int64_t> attempts_ns;
  for (const core::CoreEvent& e : r.events) {
    if (!fault_ns && e.kind == EventKind::kFault) fault_ns = e.time_ns;
    if (e.kind == EventKind::kBusRecovery) attempts_ns.push_back(e.time_ns);
    if (!recovered_ns && e.kind == EventKind::kBusState && e.code == 0) recovered_ns = e.time_ns;
  }
  ASSERT_TRUE(fault_ns.has_value());
  EXPECT_LE(*fault_ns - off_ns, 1'000'000);  // the tick that saw the bus-off
  // Recovery attempts at +0.1, +0.3, +0.7, +1.5 s: the interval doubles from 0.1 s.
  ASSERT_GE(attempts_ns.size(), 4u);
  const std::int64_t ms = 1'000'000;
  EXPECT_NEAR(static_cast<double>(attempts_ns[0] - *fault_ns), 100.0 * ms, 1.0 * ms);
  EXPECT_NEAR(static_cast<double>(attempts_ns[1] - attempts_ns[0]), 200.0 * ms, 1.0 * ms);
  EXPECT_NEAR(static_cast<double>(attempts_ns[2] - attempts_ns[1]), 400.0 * ms, 1.0 * ms);
  EXPECT_NEAR(static_cast<double>(attempts_ns[3] - attempts_ns[2]), 800.0 * ms, 1.0 * ms);
  ASSERT_TRUE(recovered_ns.has_value());
  EXPECT_GE(*recovered_ns, off_ns + 3000 * ms);
  EXPECT_LE(*recovered_ns, off_ns + 3000 * ms + 1600 * ms);  // the next attempt after 3 s
  // Still faulted until the operator's reset; then the second press drives again.
  const std::optional<double> t_reset =
      event_of(r, EventKind::kFaultReset, "accepted: enabling the drive again");
  EXPECT_TRUE(t_reset.has_value()) << r.health.last_fault_reset;
  EXPECT_GT(r.trace[row_at(r, 17.0)].cart_vel_mps, 0.9);
  const StopFigures s = stop_figures_before(r, kInjectS, 11.9);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 1.0);
  print_row("CAN bus-off", static_cast<double>(*fault_ns - off_ns) * 1e-9, s);
}

TEST(FaultReactions, FullTransmitQueueSendsTheCycleNextTickInOrder) {
  LockstepOptions o = base_options();
  struct Sent {
    std::uint32_t id;
    double t;
  };
  std::vector<Sent> sent;
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& sender, double t) {
    if (sender == "daemon" && t >= kInjectS - 0.003 && t < kInjectS + 0.01)
      sent.push_back({f.id, t});
  };
  int full_ticks = 0;
  o.before_tick = [&](double t, LockstepHooks& h) {
    const bool full = t >= kInjectS && full_ticks < 3;
    if (full) ++full_ticks;
    h.daemon_endpoint.inject_send_result(full ? std::optional(drivers::SendResult::kQueueFull)
                                              : std::nullopt);
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  // Three ticks of RPDO1 + SYNC (+ a master heartbeat when one fell due) were kept and went
  // out, oldest first, before the fourth tick's.
  EXPECT_GE(r.health.tx_queued, 6u);
  EXPECT_LE(r.health.tx_queued, 7u);
  EXPECT_EQ(r.health.tx_retried, r.health.tx_queued);
  EXPECT_EQ(r.health.tx_dropped, 0u);
  std::vector<std::uint32_t> ids;
  for (const Sent& f : sent) ids.push_back(f.id);
  const std::vector<std::uint32_t> burst = {0x201, 0x080, 0x201, 0x080, 0x201, 0x080, 0x201, 0x080};
  EXPECT_NE(std::search(ids.begin(), ids.end(), burst.begin(), burst.end()), ids.end());
  // In daemon time: crane-sim's clock stands still while no SYNC reaches it.
  std::optional<std::int64_t> full_ns, resent_ns;
  for (const core::CoreEvent& e : r.events) {
    if (!full_ns && e.kind == EventKind::kSendFailed) full_ns = e.time_ns;
    if (!resent_ns && e.kind == EventKind::kSendRetried) resent_ns = e.time_ns;
  }
  ASSERT_TRUE(full_ns && resent_ns);
  EXPECT_EQ(*resent_ns - *full_ns, 3'000'000);  // the tick after the third full one
  EXPECT_FALSE(entered(r, SupervisorState::kStopping).has_value());
  EXPECT_FALSE(entered(r, SupervisorState::kFault).has_value());
  const StopFigures s = stop_figures(r, kReleaseS);
  // Reaction: from the first full tick to the tick that sent the kept frames.
  print_row("transmit queue full (ENOBUFS, 3 ticks)",
            static_cast<double>(*resent_ns - *full_ns) * 1e-9, s);
}

// ---- MPC ------------------------------------------------------------------------------------

// The scheme the daemon runs, whose plans go wrong from a given plan on.
class FailingPlans final : public control::ControllerScheme {
 public:
  enum class How { kFailed, kNonFinite };
  FailingPlans(std::unique_ptr<control::ControllerScheme> inner, int from_plan, How how)
      : inner_(std::move(inner)), from_plan_(from_plan), how_(how) {}
  control::SchemeKind kind() const override { return inner_->kind(); }
  bool uses_mpc() const override { return inner_->uses_mpc(); }
  control::SolveStatus plan(const control::State& x, double w, control::MpcPlan& out) override {
    const control::SolveStatus s = inner_->plan(x, w, out);
    if (++plans_ < from_plan_) return s;
    if (how_ == How::kFailed) {
      out.status = control::SolveStatus::kSolverError;
      return out.status;
    }
    out.force_n = std::numeric_limits<double>::quiet_NaN();
    out.cart_velocity_next_mps = std::numeric_limits<double>::infinity();
    return s;
  }
  control::TickOutput tick(const control::State& x, double w, const control::MpcPlan& p,
                           int substep) override {
    return inner_->tick(x, w, p, substep);
  }
  void reset(const control::State& x) override { inner_->reset(x); }
  void reset_loop(const control::State& x) override { inner_->reset_loop(x); }

 private:
  std::unique_ptr<control::ControllerScheme> inner_;
  int from_plan_;
  How how_;
  int plans_ = 0;
};

class MpcFailure : public ::testing::TestWithParam<FailingPlans::How> {};

TEST_P(MpcFailure, ShiftedPlanForTheConfiguredPeriodsThenAControlledStopOnTheFallback) {
  LockstepOptions o = base_options();
  const int from_plan = static_cast<int>(std::lround(kInjectS / 0.024));
  o.wrap_scheme = [&](std::unique_ptr<control::ControllerScheme> s) {
    return std::make_unique<FailingPlans>(std::move(s), from_plan, GetParam());
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  expect_running_at_injection(r);
  const std::optional<double> t_first_bad = first_event(r, [&](const core::CoreEvent& e) {
    return e.kind == EventKind::kPlanRejected && r.sim_time_at(e.time_ns) > kInjectS - 0.1;
  });
  const std::optional<double> t_shifted = event_of(r, EventKind::kPlanShifted);
  const std::optional<double> t_stop =
      entered(r, SupervisorState::kStopping,
              "no usable MPC plan: controlled stop on the open-loop fallback");
  ASSERT_TRUE(t_first_bad && t_shifted && t_stop);
  // max_plan_age_periods (3) MPC periods on the shifted plan, then the stop.
  const double shifted_s = *t_stop - *t_first_bad;
  EXPECT_GE(shifted_s, 3 * 0.024 - 0.002);
  EXPECT_LE(shifted_s, 4 * 0.024 + 0.002);
  EXPECT_TRUE(r.health.degraded);
  EXPECT_STREQ(r.health.degraded_reason, "no usable MPC plan");
  EXPECT_EQ(r.counters.nonfinite_caught, 0u);  // a bad plan never reached the set-point
  EXPECT_EQ(r.final_state, SupervisorState::kStopped);
  const StopFigures s = stop_figures(r, *t_first_bad);
  EXPECT_TRUE(s.at_rest);
  EXPECT_LT(s.distance_m, 1.7);
  EXPECT_LT(s.residual_deg, amplitude_deg_at(r, *t_stop) + 1.0);
  print_row(GetParam() == FailingPlans::How::kFailed ? "MPC solve failed" : "MPC plan non-finite",
            *t_stop - *t_first_bad, s);
}

INSTANTIATE_TEST_SUITE_P(Kinds, MpcFailure,
                         ::testing::Values(FailingPlans::How::kFailed,
                                           FailingPlans::How::kNonFinite),
                         [](const ::testing::TestParamInfo<FailingPlans::How>& i) {
                           return i.param == FailingPlans::How::kFailed ? "Failed" : "NonFinite";
                         });

// ---- commissioning --------------------------------------------------------------------------

TEST(FaultReactions, UnknownNodeIdentityRefusesToStartNamingNodeAndObject) {
  LockstepOptions o = base_options(1.0);
  o.can.drive.node.identity = drivers::IdentityCheck{0x12345678u, 0x1u, std::nullopt};
  const LockstepResult r = crane_sim::run_lockstep(o);
  EXPECT_FALSE(r.commissioned);
  EXPECT_EQ(r.final_state, SupervisorState::kFault);
  ASSERT_FALSE(r.reports.empty());
  const std::string& e = r.reports.back().error;
  EXPECT_NE(e.find("node 1"), std::string::npos) << e;
  EXPECT_NE(e.find("0x1018"), std::string::npos) << e;
  EXPECT_NE(e.find("vendor id"), std::string::npos) << e;
  EXPECT_TRUE(r.trace.empty());  // nothing moved
  print_row("unknown node identity", std::nullopt, StopFigures{0.0, 0.0, true});
}

TEST(FaultReactions, SdoAbortAtCommissioningRefusesToStartNamingObjectAndAbortText) {
  LockstepOptions o = base_options(1.0);
  // A drive without cyclic synchronous torque: its 0x6060 takes 9 (CSV) only, so the write of
  // 10 (CST) is answered with an SDO abort.
  o.sim.drive.initial_mode = 9;
  o.before_commissioning = [](crane_sim::CraneSim& sim) {
    sim.node(SimDevice::kDrive).od().at(0x6060, 0).allowed = {9};
  };
  const LockstepResult r = crane_sim::run_lockstep(o);
  EXPECT_FALSE(r.commissioned);
  EXPECT_EQ(r.final_state, SupervisorState::kFault);
  ASSERT_FALSE(r.reports.empty());
  const std::string& e = r.reports.back().error;
  EXPECT_NE(e.find("node 1"), std::string::npos) << e;
  EXPECT_NE(e.find("0x6060"), std::string::npos) << e;
  EXPECT_NE(e.find("0x06090030 Invalid value for parameter"), std::string::npos) << e;
  std::printf("commissioning error: %s\n", e.c_str());
  EXPECT_NE(e.find("abort"), std::string::npos) << e;
  EXPECT_TRUE(r.trace.empty());
  print_row("SDO abort at commissioning", std::nullopt, StopFigures{0.0, 0.0, true});
}

}  // namespace
}  // namespace antisway
