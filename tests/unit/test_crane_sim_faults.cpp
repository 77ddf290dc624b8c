// crane-sim's fault kinds for the end-to-end fault tests, seen from a master on the in-process
// bus: a disconnected node (cut cable: nothing in, nothing out, its own consumer timer runs on),
// an inclinometer reading out of range, the plant trace, and the free run of the physics once
// the master's SYNCs stop. Expected frames come from CiA 301 / CiA 402 and the slope from the
// resolution (0.01 deg per count), not from the simulator's code.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/can/inproc_bus.hpp"
#include "tests/common/crane_sim_master.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::crane_sim {
namespace {

using drivers::CanFrame;

constexpr std::uint64_t kMs = 1'000'000;
constexpr double kInf = std::numeric_limits<double>::infinity();

SimScenario quiet_scenario() {
  SimScenario s = paper_sim_scenario();
  s.buttons.clear();
  s.disturbances.clear();
  s.sensors.cart_velocity.noise_std = 0.0;
  s.sensors.cart_position.noise_std = 0.0;
  s.sensors.theta.noise_std = 0.0;
  s.sensors.theta.delay_samples = 0;
  return s;
}

FaultInjection fault(double at_s, double until_s, SimDevice device, FaultKind kind) {
  FaultInjection f;
  f.at_s = at_s;
  f.until_s = until_s;
  f.device = device;
  f.kind = kind;
  return f;
}

class CraneSimFaults : public CraneSimMaster {
 protected:
  // Expedited SDO download of 2 or 4 bytes to the drive; true if confirmed (0x60).
  bool sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t v, int bytes) {
    const std::uint8_t cmd = bytes == 2 ? 0x2B : 0x23;
    const std::vector<CanFrame> f = round_trip(
        0x601, {cmd, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8), sub,
                static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
    for (const CanFrame& r : f) {
      if (r.id == 0x581) return r.data[0] == 0x60;
    }
    return false;
  }

  std::vector<CanFrame> sync() {
    now_ += kMs;
    return round_trip(0x080, {});
  }

  void master_heartbeat() { round_trip(0x77F, {0x05}); }

  static std::int16_t slope_of(const CanFrame& f) {
    return static_cast<std::int16_t>(f.data[0] | (f.data[1] << 8));
  }

  // NMT start, consumer of the master's heartbeat (0x7F, `timeout_ms`), Operation enabled in
  // CST with a target torque of `torque_permille` (1 N per mille on the cart).
  void operate(std::uint16_t timeout_ms, std::int16_t torque_permille) {
    ASSERT_TRUE(sdo_write(0x1016, 1, (0x7Fu << 16) | timeout_ms, 4));
    round_trip(0x000, {0x01, 0x00});
    master_heartbeat();
    ASSERT_TRUE(sdo_write(0x6040, 0, 0x0006, 2));
    ASSERT_TRUE(sdo_write(0x6040, 0, 0x0007, 2));
    ASSERT_TRUE(sdo_write(0x6040, 0, 0x000F, 2));
    ASSERT_TRUE(sdo_write(0x6071, 0, static_cast<std::uint16_t>(torque_permille), 2));
    ASSERT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  }
};

TEST_F(CraneSimFaults, DisconnectedDriveHearsNothingSaysNothingAndStopsOnItsOwnConsumer) {
  SimScenario s = quiet_scenario();
  // The physics step of SYNC i starts at i ms: disconnected from the 11th SYNC's step on.
  s.faults = {fault(0.0095, kInf, SimDevice::kDrive, FaultKind::kDisconnected)};
  start(s);
  operate(100, 400);  // 400 N: more than the 150 N of Coulomb friction, the cart moves
  for (int i = 0; i < 10; ++i) {
    const std::vector<CanFrame> f = sync();
    EXPECT_EQ(count(f, 0x181), 1) << i;  // TPDO1 and TPDO2 on every SYNC before the fault
    EXPECT_EQ(count(f, 0x281), 1) << i;
  }
  // The step of the 11th SYNC applies the fault, before the drive's TPDOs of that SYNC.
  for (int i = 0; i < 50; ++i) {
    const std::vector<CanFrame> f = sync();
    EXPECT_EQ(count(f, 0x181) + count(f, 0x281), 0) << i;
    EXPECT_EQ(count(f, 0x182), 1) << i;  // the inclinometer is still connected
    EXPECT_EQ(count(f, 0x183), 1) << i;
  }
  EXPECT_TRUE(sim_->drive().disconnected());
  // Nothing reaches it: no SDO answer, and a controlword "disable voltage" has no effect.
  std::vector<CanFrame> f = round_trip(0x601, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0});
  EXPECT_EQ(count(f, 0x581), 0);
  send(0x201, {0x00, 0x00, 0x00, 0x00});
  sync();
  EXPECT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(sim_->drive().last_force_n(), 400.0);  // the last target torque, held
  // The master's heartbeats do not reach it either: its consumer (100 ms from the last one it
  // heard, at 1 ms) times out on its own clock, it enters Fault with 0x603F = 0x8130 and stops
  // driving; the EMCY it sends is lost on the cut cable.
  now_ = 100 * kMs;
  master_heartbeat();
  now_ = 102 * kMs;
  f = round_trip(0x080, {});
  EXPECT_EQ(count(f, 0x81), 0);
  EXPECT_EQ(count(f, 0x701), 0);
  EXPECT_EQ(sim_->drive().state(), Cia402State::kFault);
  EXPECT_EQ(sim_->drive().od().at(0x603F, 0).value, 0x8130);
  EXPECT_EQ(sim_->drive().counters().master_heartbeat_timeouts, 1u);
  sync();
  EXPECT_EQ(sim_->drive().last_force_n(), 0.0);
  EXPECT_GT(sim_->drive().counters().disconnected_drops, 50u);  // SYNCs, SDO, RPDO, heartbeat
}

TEST_F(CraneSimFaults, SilentDriveStillHearsTheMasterUnlikeADisconnectedOne) {
  SimScenario s = quiet_scenario();
  s.faults = {fault(0.0, kInf, SimDevice::kDrive, FaultKind::kSilent)};
  start(s);
  operate(100, 0);
  sync();
  for (int ms = 10; ms <= 300; ms += 50) {
    now_ = ms * kMs;
    master_heartbeat();
  }
  EXPECT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);  // it heard every heartbeat
  send(0x201, {0x00, 0x00, 0x00, 0x00});                             // disable voltage reaches it
  sync();
  EXPECT_EQ(sim_->drive().state(), Cia402State::kSwitchOnDisabled);
}

TEST_F(CraneSimFaults, DisconnectionEndsAtUntilS) {
  SimScenario s = quiet_scenario();
  s.faults = {fault(0.0025, 0.0055, SimDevice::kInclinometer, FaultKind::kDisconnected)};
  start(s);
  round_trip(0x000, {0x01, 0x00});
  std::vector<int> slopes;
  for (int i = 0; i < 8; ++i) slopes.push_back(count(sync(), 0x182));
  // The physics step of SYNC i starts at i ms: disconnected for the steps starting at 3, 4 and
  // 5 ms, in [2.5 ms, 5.5 ms).
  EXPECT_EQ(slopes, (std::vector<int>{1, 1, 1, 0, 0, 0, 1, 1}));
}

TEST_F(CraneSimFaults, OutOfRangeInclinometerReportsTheConfiguredSlope) {
  SimScenario s = quiet_scenario();
  s.initial_state.theta_rad = 0.05;  // 2.8648 deg = 286 counts of 0.01 deg
  FaultInjection over = fault(0.0025, 0.0045, SimDevice::kInclinometer, FaultKind::kOutOfRange);
  FaultInjection under = fault(0.0065, 0.0075, SimDevice::kInclinometer, FaultKind::kOutOfRange);
  under.slope_deg = -45.5;
  FaultInjection saturated = fault(0.0085, kInf, SimDevice::kInclinometer, FaultKind::kOutOfRange);
  saturated.slope_deg = 400.0;  // 40000 counts do not fit the INTEGER16 of 0x6010
  s.faults = {over, under, saturated};
  start(s);
  round_trip(0x000, {0x01, 0x00});
  std::vector<int> slopes;
  for (int i = 0; i < 10; ++i) slopes.push_back(slope_of(*find(sync(), 0x182)));
  // The step of SYNC i starts at i ms. The swing (about 286 counts: the payload barely moves in
  // 10 ms), 90 deg = 9000 counts for the steps starting at 3 and 4 ms, the swing again,
  // -45.5 deg = -4550 at 7 ms, the swing, then saturated at the INTEGER16 limit from 9 ms.
  for (int i : {0, 1, 2, 5, 6, 8}) EXPECT_NEAR(slopes[i], 286, 2) << i;
  EXPECT_EQ(slopes[3], 9000);
  EXPECT_EQ(slopes[4], 9000);
  EXPECT_EQ(slopes[7], -4550);
  EXPECT_EQ(slopes[9], 32767);
}

TEST_F(CraneSimFaults, TraceHoldsTheTruePlantPerStepAndWritesCsv) {
  SimScenario s = quiet_scenario();
  s.initial_state.theta_rad = 0.1;
  start(s);
  sim_->record_trace(16);
  operate(0, 300);
  std::vector<sim::PlantState> truth;
  for (int i = 0; i < 20; ++i) {
    sync();
    truth.push_back(sim_->plant_state());
  }
  sim_->step();  // a wall-clock step
  const std::vector<PlantTraceRow>& rows = sim_->trace();
  ASSERT_EQ(rows.size(), 21u);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR(rows[i].time_s, 0.001 * static_cast<double>(i + 1), 1e-12);
    EXPECT_EQ(rows[i].cart_pos_m, truth[i].cart_pos_m);
    EXPECT_EQ(rows[i].cart_vel_mps, truth[i].cart_vel_mps);
    EXPECT_EQ(rows[i].theta_rad, truth[i].theta_rad);
    EXPECT_EQ(rows[i].theta_dot_rad_s, truth[i].theta_dot_rad_s);
    EXPECT_EQ(rows[i].drive_force_n, 300.0);
    EXPECT_EQ(rows[i].drive_state, Cia402State::kOperationEnabled);
    EXPECT_EQ(rows[i].trigger, StepTrigger::kSync);
  }
  EXPECT_EQ(rows.back().trigger, StepTrigger::kWallClock);
  EXPECT_GT(rows[19].cart_vel_mps, 0.0);  // 300 N against 150 N of friction: it moves

  const std::string path = std::string(ANTISWAY_BINARY_DIR) + "/crane_sim_trace_test.csv";
  ASSERT_TRUE(write_trace_csv(path, rows));
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "time_s,cart_pos_m,cart_vel_mps,theta_rad,theta_dot_rad_s,drive_force_n,drive_state,"
            "trigger,buttons");
  std::getline(in, line);
  std::istringstream first(line);
  std::vector<std::string> cells;
  for (std::string c; std::getline(first, c, ',');) cells.push_back(c);
  ASSERT_EQ(cells.size(), 9u) << line;
  EXPECT_EQ(cells[0], "0.001000");
  EXPECT_NEAR(std::stod(cells[3]), truth[0].theta_rad, 1e-9);
  EXPECT_EQ(cells[5], "300");
  EXPECT_EQ(cells[6], "Operation enabled");
  EXPECT_EQ(cells[7], "sync");
  EXPECT_EQ(cells[8], "0");
  int n = 1;
  while (std::getline(in, line)) ++n;
  EXPECT_EQ(n, 21);
  EXPECT_FALSE(write_trace_csv("/nonexistent-dir/trace.csv", rows));
  // The external forward button (cansend 203#01) shows in the row of the next step.
  round_trip(0x203, {0x01});
  sim_->step();
  EXPECT_EQ(sim_->trace().back().buttons, 0x01);
  EXPECT_EQ(rows.front().buttons, 0);
}

TEST_F(CraneSimFaults, PhysicsRunsFreeOnceSyncsStopAndCatchesUpFromTheLastSync) {
  start(quiet_scenario());
  sim_->set_free_run_after_ns(200 * kMs);
  sim_->record_trace(1024);
  // Before the first SYNC nothing runs, however long the master takes to commission.
  now_ = 5000 * kMs;
  sim_->poll(now_);
  EXPECT_EQ(sim_->counters().steps, 0u);
  operate(500, 400);
  for (int i = 0; i < 10; ++i) sync();  // the last SYNC at 5010 ms
  const std::uint64_t last_sync = now_;
  const double t_last_sync = sim_->time_s();
  now_ = last_sync + 199 * kMs;
  sim_->poll(now_);
  EXPECT_EQ(sim_->counters().steps, 10u);
  EXPECT_FALSE(sim_->free_running());
  // At 200 ms the 200 periods since the last SYNC are caught up at once, then one per period.
  now_ = last_sync + 200 * kMs;
  sim_->poll(now_);
  EXPECT_TRUE(sim_->free_running());
  EXPECT_EQ(sim_->counters().steps, 210u);
  now_ = last_sync + 250 * kMs + kMs / 2;
  sim_->poll(now_);
  EXPECT_EQ(sim_->counters().steps, 260u);
  EXPECT_NEAR(sim_->time_s() - t_last_sync, 0.250, 1e-9);
  EXPECT_EQ(sim_->trace().back().trigger, StepTrigger::kFreeRun);
  // The drive keeps its last torque while it still counts the master as alive...
  EXPECT_EQ(sim_->trace().back().drive_force_n, 400.0);
  // ...and stops driving once its consumer (500 ms since the heartbeat at 1 ms) times out.
  master_heartbeat();
  now_ += 501 * kMs;
  sim_->poll(now_);
  EXPECT_EQ(sim_->drive().state(), Cia402State::kFault);
  sim_->poll(now_ + 2 * kMs);
  EXPECT_EQ(sim_->trace().back().drive_force_n, 0.0);
  EXPECT_EQ(sim_->trace().back().drive_state, Cia402State::kFault);
  // A SYNC brings lockstep back: no more free steps until the next gap.
  const std::uint64_t steps = sim_->counters().steps;
  now_ += 10 * kMs;
  round_trip(0x080, {});
  EXPECT_FALSE(sim_->free_running());
  EXPECT_EQ(sim_->counters().steps, steps + 1);
  sim_->poll(now_ + 150 * kMs);
  EXPECT_EQ(sim_->counters().steps, steps + 1);
  EXPECT_EQ(sim_->counters().free_run_episodes, 1u);
}

TEST_F(CraneSimFaults, NoFreeRunUnlessAsked) {
  start(quiet_scenario());
  round_trip(0x000, {0x01, 0x00});
  sync();
  now_ += 10'000 * kMs;
  sim_->poll(now_);
  EXPECT_EQ(sim_->counters().steps, 1u);
}

}  // namespace
}  // namespace antisway::crane_sim
