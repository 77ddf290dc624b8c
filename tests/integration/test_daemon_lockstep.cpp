// The daemon's control logic (RtCycle + MpcStage + Supervisor) against crane-sim's three CANopen
// nodes on the in-process bus, in lockstep, through the paper's section V scenario: SDO
// commissioning, CiA 402 enabling, the button timeline and the +500 N disturbance at 9 s.
// Independent truth: crane-scenario's offline run of the same scheme on the same plant with the
// same estimator (tools/scenario, which never touches the bus), CiA 402 statuswords, and the
// physics of rest (cart velocity and sway near zero).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "daemon/core/supervisor.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "tests/common/near.hpp"
#include "tools/crane_sim/lockstep_harness.hpp"
#include "tools/scenario/metrics.hpp"
#include "tools/scenario/scenario_runner.hpp"

namespace antisway {
namespace {

namespace cia402 = drivers::cia402;
using core::SupervisorState;

constexpr double kRadToDeg = 57.29577951308232;

struct Rpdo {
  std::uint16_t controlword;
  std::int16_t torque_permille;
  double sim_time_s;
};

// Collects the daemon's RPDO1 frames (controlword u16 + target torque i16, CiA 402 CST mapping).
struct RpdoLog {
  std::vector<Rpdo> frames;
  std::uint64_t syncs = 0;
  std::uint64_t syncs_without_rpdo = 0;
  bool rpdo_since_sync = false;
  void on_frame(const drivers::CanFrame& f, const std::string& sender, double t) {
    if (sender != "daemon") return;
    if (f.id == 0x201 && f.len == 4) {
      frames.push_back({static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8)),
                        static_cast<std::int16_t>(f.data[2] | (f.data[3] << 8)), t});
      rpdo_since_sync = true;
    } else if (f.id == 0x080) {
      ++syncs;
      if (!rpdo_since_sync) ++syncs_without_rpdo;
      rpdo_since_sync = false;
    }
  }
};

crane_sim::LockstepOptions paper_options() {
  crane_sim::LockstepOptions o;
  o.controller = scenario::paper_scenario().controller;
  o.scheme = control::SchemeKind::kMpcPid;
  return o;
}

bool has_transition(const crane_sim::LockstepResult& r, SupervisorState to) {
  for (const core::CoreEvent& e : r.events) {
    if ((e.kind == core::EventKind::kStateChange || e.kind == core::EventKind::kFault) &&
        e.to == static_cast<std::uint8_t>(to) && e.from != e.to) {
      return true;
    }
  }
  return false;
}

std::string reason_of(const crane_sim::LockstepResult& r, SupervisorState to) {
  for (const core::CoreEvent& e : r.events) {
    if (e.to == static_cast<std::uint8_t>(to) && e.from != e.to) return e.reason;
  }
  return "";
}

void print(const char* name, const scenario::Metrics& m) {
  std::printf(
      "%-10s max|th| %.3f deg  resid %.4f deg  overshoot %.2f %%  rise %.3f s  rms %.4f m/s  "
      "dist peak %.4f m/s  dist resid %.4f deg  stop %.4f m  peak F %.1f N\n",
      name, m.max_abs_theta_deg, m.residual_sway_deg, m.overshoot_pct, m.rise_time_95_s,
      m.rms_vel_error_mps, m.disturbance_peak_dev_mps, m.disturbance_residual_sway_deg,
      m.stop_distance_m, m.peak_force_n);
}

TEST(DaemonLockstep, PaperScenarioMatchesCraneScenario) {
  RpdoLog log;
  crane_sim::LockstepOptions o = paper_options();
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& s, double t) {
    log.on_frame(f, s, t);
  };
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);

  // Commissioning of the three nodes by SDO, then CiA 402 enabling before the first press.
  ASSERT_TRUE(r.commissioned);
  ASSERT_EQ(r.reports.size(), 3u);
  for (const auto& rep : r.reports) EXPECT_TRUE(rep.ok) << rep.error;
  ASSERT_TRUE(r.ready_at_s.has_value());
  EXPECT_LT(*r.ready_at_s, 0.05);
  EXPECT_EQ(cia402::decode_state(r.final_statusword), cia402::State::kOperationEnabled);
  EXPECT_TRUE(has_transition(r, SupervisorState::kOperating));
  EXPECT_EQ(r.counters.nonfinite_caught, 0u);
  EXPECT_EQ(r.counters.expired_plan_ticks, 0u);
  EXPECT_EQ(r.counters.shifted_plan_ticks, 0u);
  EXPECT_EQ(r.mpc_failures, 0u);
  EXPECT_EQ(log.syncs_without_rpdo, 0u);
  ASSERT_EQ(r.trace.size(), 15000u);

  const scenario::ScenarioFile f = scenario::paper_scenario();
  const scenario::RunResult offline =
      scenario::run_scenario(f, scenario::RunOptions{control::SchemeKind::kMpcPid, true});
  const scenario::Metrics& a = offline.metrics;
  const scenario::Metrics b = scenario::compute_metrics(
      r.trace, scenario::metric_windows(o.sim, o.controller.reference_speed_mps, 15.0), {});
  print("offline", a);
  print("lockstep", b);

  // Tolerances. The two runs share the plant, the scheme, the estimator and the sensor noise
  // model; they differ in (1) quantisation in the devices (encoder 1/130380 m and velocity in
  // increments/s instead of 10 um and unquantised, target torque in whole per mille = 1 N), (2)
  // the buttons' 3-sample debounce in the CiA 401 driver (the press is seen 2 ms later) and
  // (3) different noise draws (crane-sim samples its sensor chain once more at power-on and
  // during the enabling ticks). The bus adds no delay here: the TPDOs of SYNC k are read at tick
  // k+1 before its force is computed, which is the offline runner's order. So: times within 5 ms
  // (two debounce samples + one tick), angles within 0.05 deg or 10 %, velocities within
  // 5 mm/s or 10 %, forces within 5 %.
  using test::near;
  EXPECT_PRED4(near, b.max_abs_theta_deg, a.max_abs_theta_deg, 0.05, 0.10);
  EXPECT_PRED4(near, b.residual_sway_deg, a.residual_sway_deg, 0.05, 0.10);
  EXPECT_PRED4(near, b.overshoot_pct, a.overshoot_pct, 0.5, 0.10);
  EXPECT_PRED4(near, b.rise_time_95_s, a.rise_time_95_s, 0.005, 0.0);
  EXPECT_PRED4(near, b.rms_vel_error_mps, a.rms_vel_error_mps, 0.005, 0.10);
  EXPECT_PRED4(near, b.disturbance_peak_dev_mps, a.disturbance_peak_dev_mps, 0.005, 0.10);
  EXPECT_PRED4(near, b.disturbance_residual_sway_deg, a.disturbance_residual_sway_deg, 0.05, 0.10);
  EXPECT_PRED4(near, b.stop_distance_m, a.stop_distance_m, 0.03, 0.05);
  EXPECT_PRED4(near, b.peak_force_n, a.peak_force_n, 5.0, 0.05);
}

// The loop estimates the rope from the inclinometer's readings and the drive's velocity
// (RopeLengthEstimator) and reports it in its health (antiswayctl status): crane-sim's rope is
// 1.8 m, the controller's model says 1.5 m. The paper's press swings the load by about 12 deg.
TEST(DaemonLockstep, TheLoopFindsTheRopeFromTheSwing) {
  crane_sim::LockstepOptions o = paper_options();
  o.sim.plant.crane.rope_length_m = 1.8;
  o.duration_s = 8.0;
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_EQ(r.health.rope_configured_m, 1.5);
  EXPECT_NEAR(r.health.rope_estimated_m, 1.8, 0.02 * 1.8);
}

// With antisway (which plans on the rope it finds), the loop's Kalman filter is retuned for it
// too: built on the MPC side (core::EstimatorRetuner), taken over by the loop between two ticks.
// With mpc-pid (the paper's scheme, which keeps the configured rope) it is not.
TEST(DaemonLockstep, AntiswayRetunesTheLoopsFilterForTheRopeItFinds) {
  crane_sim::LockstepOptions o = paper_options();
  o.sim.plant.crane.rope_length_m = 1.8;
  o.duration_s = 8.0;
  o.scheme = control::SchemeKind::kAntisway;
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_GE(r.counters.estimator_retunes, 1u);
  EXPECT_NEAR(r.health.rope_filter_m, 1.8, 0.05 * 1.8);
  EXPECT_NEAR(r.health.rope_filter_m, r.health.rope_estimated_m, 0.05 * 1.8);
  o.scheme = control::SchemeKind::kMpcPid;
  const crane_sim::LockstepResult paper = crane_sim::run_lockstep(o);
  EXPECT_EQ(paper.counters.estimator_retunes, 0u);
  EXPECT_EQ(paper.health.rope_filter_m, 1.5);
}

// `antiswayctl status` shows each node's NMT state and heartbeat age from the loop's health:
// crane-sim's three nodes are operational (0x05, CiA 301) after the commissioning's NMT start,
// and their heartbeats come every 100 ms (the producer time the daemon writes to 0x1017), so
// the last one is at most that (and a tick) old when the run ends.
TEST(DaemonLockstep, TheLoopKnowsEachNodesNmtStateAndLastHeartbeat) {
  crane_sim::LockstepOptions o = paper_options();
  o.duration_s = 3.0;
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  ASSERT_FALSE(r.sim_time_per_tick.empty());
  const std::int64_t last_tick_ns =
      r.tick0_ns + static_cast<std::int64_t>(r.sim_time_per_tick.size() - 1) * r.tick_period_ns;
  for (const auto* h :
       {&r.health.drive_heartbeat, &r.health.inclinometer_heartbeat, &r.health.io_heartbeat}) {
    EXPECT_EQ(h->nmt_state, 0x05);
    const std::int64_t age_ns = last_tick_ns - static_cast<std::int64_t>(h->last_heartbeat_ns);
    EXPECT_GE(age_ns, 0);
    EXPECT_LE(age_ns, 100'000'000 + r.tick_period_ns);
  }
}

TEST(DaemonLockstep, StopRequestWhileMovingStopsWithoutSwayAndDisablesTheDrive) {
  RpdoLog log;
  crane_sim::LockstepOptions o = paper_options();
  o.sim.disturbances.clear();
  o.stop_at_s = 3.0;  // cruising at 1 m/s with the button held
  o.duration_s = 15.0;
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& s, double t) {
    log.on_frame(f, s, t);
  };
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_TRUE(has_transition(r, SupervisorState::kStopping));
  EXPECT_EQ(reason_of(r, SupervisorState::kStopping), "stop requested (signal)");
  EXPECT_EQ(r.final_state, SupervisorState::kStopped) << core::to_string(r.final_state);
  EXPECT_EQ(reason_of(r, SupervisorState::kStopped), "drive disabled at rest");
  // The master saw the drive leave Operation enabled (CiA 402: Switch on disabled after
  // Disable voltage, statusword 0x0250 masked by 0x4F), and its last command was Disable voltage.
  EXPECT_EQ(cia402::decode_state(r.final_statusword), cia402::State::kSwitchOnDisabled);
  ASSERT_FALSE(log.frames.empty());
  EXPECT_EQ(log.frames.back().controlword, cia402::controlword::kDisableVoltage);

  const control::CraneParams& p = o.sim.plant.crane;
  const double omega = std::sqrt(p.gravity_mps2 / p.rope_length_m);
  double v_at_request = 0.0, max_theta_after = 0.0;
  for (const auto& row : r.trace) {
    if (std::abs(row.t_s - 3.0) < 1e-9) v_at_request = row.cart_vel_mps;
    if (row.t_s >= 3.0) max_theta_after = std::max(max_theta_after, std::abs(row.theta_rad));
  }
  EXPECT_GT(v_at_request, 0.9);
  const auto& last = r.trace.back();
  const double amplitude = std::hypot(last.theta_rad, last.theta_dot_radps / omega);
  EXPECT_LT(std::abs(last.cart_vel_mps), 0.005);
  // An abrupt stop of a cart at v (much shorter than a pendulum period) leaves the payload
  // swinging with amplitude v * omega / g; the controlled stop leaves at most a quarter of it.
  const double abrupt = v_at_request * omega / p.gravity_mps2;
  EXPECT_LT(amplitude, 0.25 * abrupt);
  // While braking, the scheme sways the load no more than when the operator releases the
  // button (crane-scenario's offline run of the same scheme: max |theta| over press and release).
  const scenario::RunResult offline = scenario::run_scenario(
      scenario::paper_scenario(), scenario::RunOptions{control::SchemeKind::kMpcPid, true});
  EXPECT_LT(max_theta_after * kRadToDeg, 1.05 * offline.metrics.max_abs_theta_deg);
  std::printf(
      "stop: v %.3f m/s at the request; max |theta| after %.2f deg; residual amplitude %.2f deg "
      "(abrupt stop: %.2f deg); stopped at %.3f s\n",
      v_at_request, max_theta_after * kRadToDeg, amplitude * kRadToDeg, abrupt * kRadToDeg, [&] {
        for (const auto& e : r.events) {
          if (e.to == static_cast<std::uint8_t>(SupervisorState::kStopped) && e.from != e.to) {
            return e.time_ns * 1e-9 - 1.0;
          }
        }
        return -1.0;
      }());
}

// Delegates to the real scheme; one tick returns NaN.
class NanAtTick final : public control::ControllerScheme {
 public:
  NanAtTick(std::unique_ptr<control::ControllerScheme> inner, int nan_tick)
      : inner_(std::move(inner)), nan_tick_(nan_tick) {}
  control::SchemeKind kind() const override { return inner_->kind(); }
  bool uses_mpc() const override { return inner_->uses_mpc(); }
  control::SolveStatus plan(const control::State& x, double w, control::MpcPlan& out) override {
    return inner_->plan(x, w, out);
  }
  control::TickOutput tick(const control::State& x, double w, const control::MpcPlan& plan,
                           int substep) override {
    control::TickOutput out = inner_->tick(x, w, plan, substep);
    if (ticks_++ == nan_tick_) out.force_n = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  void reset(const control::State& x) override { inner_->reset(x); }

 private:
  std::unique_ptr<control::ControllerScheme> inner_;
  int nan_tick_;
  int ticks_ = 0;
};

TEST(DaemonLockstep, NanInTheForcePathNeverReachesTheBus) {
  RpdoLog log;
  crane_sim::LockstepOptions o = paper_options();
  o.sim.disturbances.clear();
  o.duration_s = 15.0;
  o.wrap_scheme = [](std::unique_ptr<control::ControllerScheme> s) {
    return std::make_unique<NanAtTick>(std::move(s), 2500);  // ~2.5 s, moving at 1 m/s
  };
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& s, double t) {
    log.on_frame(f, s, t);
  };
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  EXPECT_EQ(r.counters.nonfinite_caught, 1u);
  // Every SYNC was preceded by a well-formed RPDO1: the NaN tick sent one too.
  EXPECT_EQ(log.syncs_without_rpdo, 0u);
  EXPECT_EQ(log.frames.size(), log.syncs);
  // The NaN tick sent zero torque with the drive still enabled, and a controlled stop followed.
  bool zero_while_moving = false;
  for (std::size_t i = 1; i < log.frames.size(); ++i) {
    if (log.frames[i].controlword == cia402::controlword::kEnableOperation &&
        log.frames[i].torque_permille == 0 && log.frames[i - 1].torque_permille != 0 &&
        log.frames[i].sim_time_s > 2.0 && log.frames[i].sim_time_s < 3.0) {
      zero_while_moving = true;
    }
  }
  EXPECT_TRUE(zero_while_moving);
  EXPECT_EQ(reason_of(r, SupervisorState::kStopping), "non-finite force command");
  EXPECT_EQ(r.final_state, SupervisorState::kStopped) << core::to_string(r.final_state);
}

// The drive's own velocity loop (CSV, mode 9): RPDO1 carries the MPC's predicted cart velocity as
// target velocity and u_bar_1 as torque offset; commissioning remaps RPDO1 and switches the mode.
TEST(DaemonLockstep, VelocityModeUsesTheDrivesVelocityLoop) {
  std::uint64_t rpdo8 = 0, rpdo_other = 0;
  crane_sim::LockstepOptions o = paper_options();
  o.can.drive.mode = cia402::Mode::kCyclicSynchronousVelocity;
  o.on_frame = [&](const drivers::CanFrame& f, const std::string& sender, double) {
    if (sender == "daemon" && f.id == 0x201) (f.len == 8 ? rpdo8 : rpdo_other)++;
  };
  const crane_sim::LockstepResult r = crane_sim::run_lockstep(o);
  ASSERT_TRUE(r.commissioned);
  ASSERT_EQ(r.reports.size(), 3u);
  EXPECT_TRUE(r.reports[0].ok) << r.reports[0].error;
  EXPECT_EQ(r.reports[0].mode_displayed, std::optional<std::int8_t>(9));
  EXPECT_TRUE(has_transition(r, SupervisorState::kOperating));
  EXPECT_GT(rpdo8, 14000u);  // controlword + target velocity (i32) + torque offset (i16)
  EXPECT_EQ(rpdo_other, 0u);
  const scenario::Metrics m = scenario::compute_metrics(
      r.trace, scenario::metric_windows(o.sim, o.controller.reference_speed_mps, 15.0), {});
  print("csv", m);
  // The drive's loop (crane-sim: PI, 3000 N/(m/s)) follows the MPC's velocity as the daemon's
  // own PID does: the load reaches the speed, and the paper's claim against standard MPC
  // (RMS error 0.29 m/s, residual sway 5.7 deg on this crane) holds in this mode too.
  EXPECT_LT(m.rise_time_95_s, 1.5);
  EXPECT_LT(m.rms_vel_error_mps, 0.1);
  EXPECT_LT(m.residual_sway_deg, 0.75 * 5.67);
  EXPECT_LE(m.peak_force_n, 1000.0 + 1e-9);
}

}  // namespace
}  // namespace antisway
