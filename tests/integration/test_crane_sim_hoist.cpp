// crane-sim's node 4, the hoist drive (issue 15), seen from a master endpoint on the in-process
// bus: SDO uploads, NMT, the CiA 402 statusword patterns, the rope moved by a target velocity
// (distance from the ramp and the first-order speed loop by hand), TPDO bytes from the drum
// scaling by hand, the brake holding while disabled, the end stop's EMCY bytes; the scenario
// file's hoist section; and a scenario without a hoist stepping the fixed-rope plant as before.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "common/config/config_error.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "tests/common/crane_sim_master.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"
#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::crane_sim {
namespace {

using drivers::CanFrame;
using Bytes = std::array<std::uint8_t, 8>;

constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint8_t kHoist = 4;

SimScenario quiet_scenario() {
  SimScenario s = paper_sim_scenario();
  s.buttons.clear();
  s.disturbances.clear();
  s.sensors.cart_velocity.noise_std = 0.0;
  s.sensors.theta.noise_std = 0.0;
  return s;
}

// The hoist with a P speed loop (integral corner 0): with the preload holding the weight exactly
// the rope speed follows l'' = wb (vr - l'), a first-order lag, on a 10 kg payload hanging still
// (theta 0, the cart held by its Coulomb friction).
SimScenario hoist_scenario() {
  SimScenario s = quiet_scenario();
  HoistSettings h;
  h.initial_rope_length_m = 1.5;
  h.min_rope_length_m = 0.5;
  h.max_rope_length_m = 1.7;
  h.rope_length_at_reference_m = 1.0;
  h.reference_position_increments = 1000;
  h.drive.integral_corner_rad_s = 0.0;
  h.drive.speed_bandwidth_rad_s = 20.0;
  h.drive.tuned_mass_kg = 10.0;
  h.drive.max_accel_mps2 = 0.5;
  h.drive.max_speed_mps = 0.5;
  s.hoist = h;
  return s;
}

// 4096 increments per motor revolution, 20 motor revolutions per drum revolution, one fall,
// drum 0.2 m: 81920 increments per pi * 0.2 m of rope.
const double kIncrementsPerMetre = 4096.0 * 20.0 / (std::numbers::pi * 0.2);

std::int32_t le32(const std::uint8_t* p) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(p[0]) | std::uint32_t{p[1]} << 8 |
                                   std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24);
}

class CraneSimHoistTest : public CraneSimMaster {
 protected:
  std::vector<CanFrame> sync() {
    now_ += kMs;
    return round_trip(0x080, {});
  }

  // RPDO1 of the hoist: controlword, target velocity (increments/s), little endian.
  void rpdo1(std::uint16_t cw, std::int32_t velocity) {
    const auto v = static_cast<std::uint32_t>(velocity);
    send(0x204, {static_cast<std::uint8_t>(cw), static_cast<std::uint8_t>(cw >> 8),
                 static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                 static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
  }

  // The statusword in the TPDO1 of this SYNC's answer.
  static std::uint16_t statusword_of(const std::vector<CanFrame>& frames) {
    const CanFrame* t = find(frames, 0x184);
    EXPECT_NE(t, nullptr) << "no TPDO1 from the hoist";
    if (!t) return 0;
    EXPECT_EQ(t->len, 6);
    return static_cast<std::uint16_t>(t->data[0] | t->data[1] << 8);
  }

  double rope_length_m() const { return sim_->hoist_plant().plant().state().rope_length_m; }
};

TEST_F(CraneSimHoistTest, BootsAndAnswersSdoUploadsWithTheDrumScaling) {
  start(hoist_scenario());
  const CanFrame* boot = find(frames_, 0x704);
  ASSERT_NE(boot, nullptr);
  EXPECT_EQ(boot->len, 1);
  EXPECT_EQ(boot->data[0], 0x00);
  // 0x1000 device type: CiA 402 (0x0192), servo drive (0x0002).
  EXPECT_EQ(sdo(kHoist, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  // 0x6064 at 1.5 m: 1000 + 0.5 m * 130379.73 = 66189.86 -> 66190 = 0x0001028E.
  EXPECT_EQ(sdo(kHoist, {0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x43, 0x64, 0x60, 0x00, 0x8E, 0x02, 0x01, 0x00}));
  // 0x607D:2, the max length 1.7 m: 1000 + 0.7 * 130379.73 = 92265.81 -> 92266 = 0x0001686A.
  EXPECT_EQ(sdo(kHoist, {0x40, 0x7D, 0x60, 0x02, 0, 0, 0, 0}),
            (Bytes{0x43, 0x7D, 0x60, 0x02, 0x6A, 0x68, 0x01, 0x00}));
  // 0x6041 in switch on disabled: 0x0250.
  EXPECT_EQ(sdo(kHoist, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x4B, 0x41, 0x60, 0x00, 0x50, 0x02, 0x00, 0x00}));
}

TEST_F(CraneSimHoistTest, ReevingGearAndDrumEnterTheScaling) {
  SimScenario s = hoist_scenario();
  s.hoist->reeving = 2;
  s.hoist->gear_motor_revs = 10;
  s.hoist->drum_diameter_m = 0.25;
  s.hoist->initial_rope_length_m = 1.6;
  s.hoist->rope_length_at_reference_m = 1.1;
  s.hoist->reference_position_increments = 0;
  s.hoist->drive.integral_corner_rad_s = 2.0;
  start(s);
  // 4096 * 10 * 2 / (pi * 0.25) = 104303.78 increments per metre; 0.5 m beyond the reference:
  // 52151.89 -> 52152 = 0x0000CBB8.
  EXPECT_EQ(sdo(kHoist, {0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x43, 0x64, 0x60, 0x00, 0xB8, 0xCB, 0x00, 0x00}));
  // 0x6092:1, rope per drum revolution: pi * 0.25 / 2 m = 392699.08 um -> 392699 = 0x0005FDFB.
  EXPECT_EQ(sdo(kHoist, {0x40, 0x92, 0x60, 0x01, 0, 0, 0, 0}),
            (Bytes{0x43, 0x92, 0x60, 0x01, 0xFB, 0xFD, 0x05, 0x00}));
  round_trip(0x000, {0x01, kHoist});
  rpdo1(0x0006, 0);
  sync();
  rpdo1(0x000F, 0);
  std::vector<CanFrame> out;
  for (int k = 0; k < 100; ++k) out = sync();
  // Holding 10 kg: 98.1 N / 2 falls * 0.125 m / 10 = 0.613 Nm on the motor, of 2 Nm: 306.6
  // per mille.
  const CanFrame* t2 = find(out, 0x284);
  ASSERT_NE(t2, nullptr);
  EXPECT_NEAR(static_cast<std::int16_t>(t2->data[4] | t2->data[5] << 8), -307, 1);
}

TEST_F(CraneSimHoistTest, TargetVelocityMovesTheRopeByTheRampAndTheLag) {
  start(hoist_scenario());
  round_trip(0x000, {0x01, kHoist});  // NMT start node 4 only
  std::vector<CanFrame> out = sync();
  EXPECT_EQ(statusword_of(out), 0x0250);
  EXPECT_EQ(find(out, 0x181), nullptr) << "the travel drive is still pre-operational";

  rpdo1(0x0006, 0);  // shutdown
  EXPECT_EQ(statusword_of(sync()), 0x0231);
  rpdo1(0x0007, 0);  // switch on
  EXPECT_EQ(statusword_of(sync()), 0x0233);
  // Disabled: the brake holds the 10 kg payload, the rope does not move at all.
  for (int k = 0; k < 200; ++k) out = sync();
  EXPECT_EQ(rope_length_m(), 1.5);
  EXPECT_TRUE(sim_->hoist_plant().plant().state().brake_closed);
  const CanFrame* t2 = find(out, 0x284);
  ASSERT_NE(t2, nullptr);
  ASSERT_EQ(t2->len, 6);
  EXPECT_EQ(le32(t2->data.data()), 66190);
  EXPECT_EQ(t2->data[4] | t2->data[5] << 8, 0) << "no torque with the brake closed";

  rpdo1(0x000F, 0);  // enable operation: at rest, target 0 reached, CSV follows: 0x1637
  EXPECT_EQ(statusword_of(sync()), 0x1637);
  EXPECT_FALSE(sim_->hoist_plant().plant().state().brake_closed);

  // 0.2 m/s of rope: 0.2 * 130379.73 = 26076 increments/s. The ramp at 0.5 m/s^2 reaches it after
  // 0.4 s; over 1 s the reference covers 0.5 * 0.5 * 0.4^2 + 0.2 * 0.6 = 0.16 m, and the lag
  // of the first-order loop, integral of (vr - v) = v(1 s) / wb = 0.2 / 20 = 0.01 m, leaves
  // 0.15 m (the lag's transient exp(-20 * 0.6) is gone). The drive's ramp steps at the start of
  // each 1 ms loop period, so it leads the continuous ramp by one period: 0.2 m/s * 1 ms more.
  const double l0 = rope_length_m();
  EXPECT_NEAR(l0, 1.5, 1e-6);
  rpdo1(0x000F, 26076);
  for (int k = 0; k < 1000; ++k) out = sync();
  const double l1 = rope_length_m();
  EXPECT_NEAR(l1 - l0, 0.15 + 0.0002, 5e-5);
  RecordProperty("rope_moved_um", std::to_string(std::lround((l1 - l0) * 1e6)));
  // TPDO2: the position by the documented formula, the torque F = m g (steady speed) referred to
  // the motor, negative (it pulls against the paying-out direction): 98.1 N * 0.1 m / 20 / 2 Nm =
  // 245.25 per mille.
  t2 = find(out, 0x284);
  ASSERT_NE(t2, nullptr);
  EXPECT_EQ(le32(t2->data.data()), std::lround(1000 + (l1 - 1.0) * kIncrementsPerMetre));
  EXPECT_NEAR(static_cast<std::int16_t>(t2->data[4] | t2->data[5] << 8), -245, 1);
  const CanFrame* t1 = find(out, 0x184);
  ASSERT_NE(t1, nullptr);
  EXPECT_NEAR(le32(t1->data.data() + 2), 26076, 0.0005 * kIncrementsPerMetre);
  EXPECT_EQ(t1->data[0] | t1->data[1] << 8, 0x1637) << "at the target, within 0.01 m/s";

  // On to the end stop at 1.7 m: about 0.25 s more at 0.2 m/s. The EMCY: code 0x8612 little
  // endian, error register generic | device profile = 0x21, five zero bytes.
  const CanFrame* emcy = nullptr;
  int syncs = 0;
  while (!emcy && syncs < 400) {
    out = sync();
    ++syncs;
    emcy = find(out, 0x084);
  }
  ASSERT_NE(emcy, nullptr) << "no EMCY at the end stop";
  EXPECT_NEAR(syncs, (1.7 - l1) / 0.2 * 1000, 3);
  RecordProperty("syncs_to_end_stop", syncs);
  EXPECT_EQ(emcy->len, 8);
  EXPECT_EQ(emcy->data, (Bytes{0x12, 0x86, 0x21, 0, 0, 0, 0, 0}));
  EXPECT_EQ(statusword_of(out), 0x0218);  // fault
  const double stopped = rope_length_m();
  EXPECT_GT(stopped, 1.7);
  EXPECT_LT(stopped, 1.7 + 0.2 * 0.001 + 1e-6) << "beyond the end stop by one loop period";
  for (int k = 0; k < 100; ++k) out = sync();
  EXPECT_EQ(rope_length_m(), stopped) << "the brake holds after the fault";
  EXPECT_EQ(sdo(kHoist, {0x40, 0x3F, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x4B, 0x3F, 0x60, 0x00, 0x12, 0x86, 0x00, 0x00}));

  // Fault reset (bit 7 rising: EMCY error reset, 0x603F 0), enable again: beyond the stop at
  // rest is no fault, hauling in brings the rope back into range.
  rpdo1(0x0080, 0);
  out = sync();
  EXPECT_EQ(statusword_of(out), 0x0250);
  emcy = find(out, 0x084);
  ASSERT_NE(emcy, nullptr);
  EXPECT_EQ(emcy->data, (Bytes{0, 0, 0, 0, 0, 0, 0, 0}));
  rpdo1(0x0006, 0);
  sync();
  rpdo1(0x000F, -13038);  // hauling in at 0.1 m/s
  std::vector<CanFrame> all;
  for (int k = 0; k < 300; ++k) {
    out = sync();
    all.insert(all.end(), out.begin(), out.end());
  }
  EXPECT_EQ(find(all, 0x084), nullptr);
  EXPECT_EQ(statusword_of(out), 0x1637);
  // 0.3 s: the ramp to 0.1 m/s takes 0.2 s (0.01 m), then 0.1 s at 0.1 m/s (0.01 m), less the
  // lag v(0.3 s) / wb, v = 0.1 - 0.025 (1 - exp(-4)) exp(-2) = 0.0967 m/s: 0.0048 m; plus the
  // ramp's one-period lead 0.1 mm: 0.0153 m back in.
  EXPECT_NEAR(stopped - rope_length_m(), 0.0153, 3e-4);
}

TEST_F(CraneSimHoistTest, QuickStopRampsToRestThenTheBrakeCloses) {
  start(hoist_scenario());
  round_trip(0x000, {0x01, kHoist});
  rpdo1(0x0006, 0);
  sync();
  rpdo1(0x000F, 0);
  sync();
  rpdo1(0x000F, -26076);  // hauling in at 0.2 m/s
  for (int k = 0; k < 600; ++k) sync();
  ASSERT_NEAR(sim_->hoist_plant().plant().state().rope_speed_mps, -0.2, 1e-3);
  rpdo1(0x000B, -26076);  // quick stop (bit 2 low), option 2: ramp down, switch on disabled
  std::vector<CanFrame> out = sync();
  EXPECT_EQ(statusword_of(out), 0x0217);  // quick stop active
  // The ramp at 0.5 m/s^2 takes 0.4 s from 0.2 m/s; the first-order loop lags a ramp by a / wb =
  // 0.025 m/s, which decays as exp(-wb t) into the 0.01 m/s window after ln(2.5) / 20 = 45.8 ms:
  // 446 SYNCs.
  int syncs = 1;
  while (statusword_of(out) != 0x0250 && syncs < 1000) {
    out = sync();
    ++syncs;
  }
  EXPECT_EQ(statusword_of(out), 0x0250);
  RecordProperty("quick_stop_syncs", syncs);
  EXPECT_NEAR(syncs, 446, 2);
  EXPECT_TRUE(sim_->hoist_plant().plant().state().brake_closed);
}

TEST_F(CraneSimHoistTest, RpdoDeadlineMissQuickStopsAndOption6HoldsOnTheBrake) {
  start(hoist_scenario());
  // 0x1400:5 RPDO1 deadline 20 ms (u16), 0x605A quick stop option 6 (i16): expedited downloads.
  EXPECT_EQ(sdo(kHoist, {0x2B, 0x00, 0x14, 0x05, 0x14, 0x00, 0, 0}),
            (Bytes{0x60, 0x00, 0x14, 0x05, 0, 0, 0, 0}));
  EXPECT_EQ(sdo(kHoist, {0x2B, 0x5A, 0x60, 0x00, 0x06, 0x00, 0, 0}),
            (Bytes{0x60, 0x5A, 0x60, 0x00, 0, 0, 0, 0}));
  round_trip(0x000, {0x01, kHoist});
  rpdo1(0x0006, 0);
  sync();
  std::vector<CanFrame> out;
  for (int k = 0; k < 300; ++k) {  // the master's RPDO1 every SYNC, lowering at 0.1 m/s
    rpdo1(0x000F, 13038);
    out = sync();
  }
  ASSERT_EQ(statusword_of(out), 0x1637);
  // The RPDOs stop, the SYNCs go on: 20 ms after the last one, EMCY 0x8250 (RPDO timeout, error
  // register generic | communication) and quick stop active.
  const CanFrame* emcy = nullptr;
  int syncs = 0;
  for (; syncs < 40 && !emcy; ++syncs) {
    out = sync();
    emcy = find(out, 0x084);
  }
  ASSERT_NE(emcy, nullptr);
  EXPECT_NEAR(syncs, 20, 1);
  EXPECT_EQ(emcy->data, (Bytes{0x50, 0x82, 0x11, 0, 0, 0, 0, 0}));
  EXPECT_EQ(sim_->hoist().state(), Cia402State::kQuickStopActive);
  // Ramped to rest (0.2 s + the lag), then held by the brake in quick stop active: statusword
  // quick stop active | target reached = 0x0617.
  for (int k = 0; k < 400; ++k) out = sync();
  EXPECT_EQ(statusword_of(out), 0x0617);
  EXPECT_TRUE(sim_->hoist_plant().plant().state().brake_closed);
  const double held = rope_length_m();
  for (int k = 0; k < 100; ++k) out = sync();
  EXPECT_EQ(rope_length_m(), held);
  // Enable operation again (transition 16, option 6): the brake opens.
  rpdo1(0x000F, 0);
  EXPECT_EQ(statusword_of(sync()), 0x1637);
  EXPECT_FALSE(sim_->hoist_plant().plant().state().brake_closed);
}

TEST_F(CraneSimHoistTest, EmcyInjectionFaultsTheHoistAndClosesTheBrake) {
  SimScenario s = hoist_scenario();
  FaultInjection f;
  f.at_s = 0.0105;
  f.device = SimDevice::kHoist;
  f.kind = FaultKind::kEmcy;
  f.emcy_code = 0x2310;
  s.faults = {f};
  start(s);
  round_trip(0x000, {0x01, kHoist});
  rpdo1(0x0006, 0);
  sync();
  rpdo1(0x000F, 0);
  sync();
  std::vector<CanFrame> out;
  const CanFrame* emcy = nullptr;
  int syncs = 0;
  for (; syncs < 20 && !emcy; ++syncs) {
    out = sync();
    emcy = find(out, 0x084);
  }
  ASSERT_NE(emcy, nullptr);
  // Faults apply at the start of a step, at the time reached so far: 11 ms >= 10.5 ms is the
  // start of step 12, the 10th SYNC after the two above.
  EXPECT_EQ(syncs, 10);
  EXPECT_EQ(emcy->data, (Bytes{0x10, 0x23, 0x01, 0, 0, 0, 0, 0}));
  EXPECT_EQ(sim_->hoist().state(), Cia402State::kFault);
  EXPECT_TRUE(sim_->hoist_plant().plant().state().brake_closed);
}

TEST_F(CraneSimHoistTest, MasterHeartbeatLossFaultsTheHoistAndTheBrakeHoldsTheRope) {
  start(hoist_scenario());
  // Consume master node 0x7F's heartbeat with 100 ms (0x1016:1 = 0x007F0064), by SDO download.
  EXPECT_EQ(sdo(kHoist, {0x23, 0x16, 0x10, 0x01, 0x64, 0x00, 0x7F, 0x00}),
            (Bytes{0x60, 0x16, 0x10, 0x01, 0, 0, 0, 0}));
  round_trip(0x000, {0x01, kHoist});
  round_trip(0x77F, {0x05});
  const std::uint64_t last_heartbeat = now_;
  rpdo1(0x0006, 0);
  sync();
  rpdo1(0x000F, 13038);  // lowering at 0.1 m/s
  std::vector<CanFrame> out;
  for (int k = 0; k < 97; ++k) out = sync();  // the SYNCs go on, the heartbeats stopped
  EXPECT_EQ(sim_->hoist().state(), Cia402State::kOperationEnabled);
  EXPECT_GT(sim_->hoist_plant().plant().state().rope_speed_mps, 0.02);
  now_ = last_heartbeat + 101 * kMs;
  out = round_trip(0x080, {});
  // EMCY 0x8130 (heartbeat error), error register generic | communication = 0x11.
  const CanFrame* emcy = find(out, 0x084);
  ASSERT_NE(emcy, nullptr);
  EXPECT_EQ(emcy->data, (Bytes{0x30, 0x81, 0x11, 0, 0, 0, 0, 0}));
  EXPECT_EQ(sim_->hoist().state(), Cia402State::kFault);
  EXPECT_TRUE(sim_->hoist_plant().plant().state().brake_closed);
  const double held = rope_length_m();
  for (int k = 0; k < 50; ++k) sync();
  EXPECT_EQ(rope_length_m(), held);
}

TEST_F(CraneSimHoistTest, ProfileVelocityModeAndHalt) {
  start(hoist_scenario());
  // 0x6060 = 3 by SDO (expedited download, one byte): the response 0x60.
  EXPECT_EQ(sdo(kHoist, {0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0}),
            (Bytes{0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  // Mode 10 is not the hoist's: abort 0x06090030 (value range exceeded).
  EXPECT_EQ(sdo(kHoist, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}),
            (Bytes{0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}));
  round_trip(0x000, {0x01, kHoist});
  rpdo1(0x0006, 0);
  sync();
  rpdo1(0x000F, 0);
  // PV: bit 12 is "speed = 0", bit 10 target reached: at rest with target 0, 0x1637.
  EXPECT_EQ(statusword_of(sync()), 0x1637);
  rpdo1(0x000F, 26076);
  std::vector<CanFrame> out;
  for (int k = 0; k < 800; ++k) out = sync();
  EXPECT_EQ(statusword_of(out), 0x0637);  // moving at the target: bit 12 clear
  rpdo1(0x010F, 26076);  // halt: reference 0 through the ramp, the brake stays open
  for (int k = 0; k < 800; ++k) out = sync();
  EXPECT_EQ(statusword_of(out), 0x1637);
  EXPECT_FALSE(sim_->hoist_plant().plant().state().brake_closed);
  EXPECT_NEAR(sim_->hoist_plant().plant().state().rope_speed_mps, 0.0, 1e-4);
}

TEST_F(CraneSimHoistTest, DisconnectedHoistSendsNothingAndAnswersNothing) {
  SimScenario s = hoist_scenario();
  FaultInjection f;
  f.at_s = 0.0;
  f.device = SimDevice::kHoist;
  f.kind = FaultKind::kDisconnected;
  s.faults = {f};
  start(s);
  EXPECT_NE(find(frames_, 0x704), nullptr) << "booted before the cut";
  round_trip(0x000, {0x01, 0x00});
  sync();  // the first step applies the fault
  std::vector<CanFrame> all;
  for (int k = 0; k < 300; ++k) {
    const std::vector<CanFrame> out = sync();
    all.insert(all.end(), out.begin(), out.end());
  }
  EXPECT_NE(find(all, 0x181), nullptr) << "the travel drive goes on";
  for (const std::uint32_t id : {0x184u, 0x284u, 0x704u, 0x084u}) {
    EXPECT_EQ(find(all, id), nullptr) << std::hex << "0x" << id;
  }
  send(0x604, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0});
  sim_->poll(now_);
  EXPECT_EQ(find(drain(), 0x584), nullptr);
}

TEST_F(CraneSimHoistTest, ShippedHoistFileHoldsTheLoadWhenTheBrakeOpens) {
  const SimScenario s =
      load_sim_scenario(std::string(ANTISWAY_SOURCE_DIR) + "/config/sim/hoist.yaml");
  ASSERT_TRUE(s.hoist.has_value());
  EXPECT_EQ(s.hoist->max_rope_length_m, 3.0);
  EXPECT_EQ(s.hoist->drive.integral_corner_rad_s, 2.0);
  start(s);
  round_trip(0x000, {0x01, kHoist});
  rpdo1(0x0006, 0);
  sync();
  rpdo1(0x000F, 0);
  for (int k = 0; k < 900; ++k) sync();  // before the forward button at 1 s
  // The integrator preloaded with the weight: the drive takes the load over without a sag.
  EXPECT_FALSE(sim_->hoist_plant().plant().state().brake_closed);
  EXPECT_NEAR(rope_length_m(), 1.5, 1e-6);
}

// The cart pushed by the travel drive in CST for 0.5 s and left to swing: without a hoist section
// the trace is sim::NonlinearCrane stepped with the traced forces (each SYNC one 1 ms step, the
// drive's loop period), bit for bit; with a hoist whose brake stays closed (node 4 never enabled)
// the cart and pendulum are the same, bit for bit, on this build (the README's claim for
// HoistingCrane with the brake closed).
std::vector<PlantTraceRow> push_and_swing(const SimScenario& s) {
  drivers::InprocBus bus;
  auto master = bus.attach("master", 1 << 16);
  auto ep = bus.attach("crane-sim", 1 << 16);
  CraneSim sim(*ep, s, Stepping::kLockstep);
  sim.record_trace(2000);
  std::uint64_t now = kMs;
  sim.power_on(now);
  auto send = [&](std::uint32_t id, std::vector<std::uint8_t> d) {
    CanFrame f;
    f.id = id;
    f.len = static_cast<std::uint8_t>(d.size());
    for (std::size_t i = 0; i < d.size(); ++i) f.data[i] = d[i];
    master->send(f);
    sim.poll(now);
  };
  send(0x000, {0x01, 0x00});
  for (const std::uint16_t cw : {0x0006, 0x0007, 0x000F}) {
    send(0x601, {0x2B, 0x40, 0x60, 0x00, static_cast<std::uint8_t>(cw), 0, 0, 0});
  }
  send(0x601, {0x2B, 0x71, 0x60, 0x00, 0x2C, 0x01, 0, 0});  // target torque 300 per mille
  for (int k = 0; k < 1500; ++k) {
    if (k == 500) send(0x601, {0x2B, 0x71, 0x60, 0x00, 0, 0, 0, 0});
    now += kMs;
    send(0x080, {});
    CanFrame f;
    while (master->receive(f)) {
    }
  }
  EXPECT_EQ(sim.drive().state(), Cia402State::kOperationEnabled);
  return sim.trace();
}

TEST(CraneSimHoistPlant, WithoutAHoistTheFixedRopePlantStepsAsBefore) {
  SimScenario s = quiet_scenario();
  const std::vector<PlantTraceRow> fixed = push_and_swing(s);
  ASSERT_EQ(fixed.size(), 1500u);
  ASSERT_GT(fixed.back().cart_pos_m, 0.05) << "the cart moved";
  ASSERT_GT(std::abs(fixed.back().theta_rad), 0.005) << "the payload swings";

  sim::NonlinearCrane replay(s.plant);
  replay.reset(s.initial_state);
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    replay.step(fixed[k].drive_force_n, 0.0, 0.001);
    ASSERT_EQ(replay.state().cart_pos_m, fixed[k].cart_pos_m) << "row " << k;
    ASSERT_EQ(replay.state().cart_vel_mps, fixed[k].cart_vel_mps) << "row " << k;
    ASSERT_EQ(replay.state().theta_rad, fixed[k].theta_rad) << "row " << k;
    ASSERT_EQ(replay.state().theta_dot_rad_s, fixed[k].theta_dot_rad_s) << "row " << k;
  }

  s.hoist = HoistSettings{};  // rope 1.5 m as the fixed plant's, node 4 never enabled
  const std::vector<PlantTraceRow> braked = push_and_swing(s);
  ASSERT_EQ(braked.size(), fixed.size());
  for (std::size_t k = 0; k < fixed.size(); ++k) {
    ASSERT_EQ(braked[k].cart_pos_m, fixed[k].cart_pos_m) << "row " << k;
    ASSERT_EQ(braked[k].cart_vel_mps, fixed[k].cart_vel_mps) << "row " << k;
    ASSERT_EQ(braked[k].theta_rad, fixed[k].theta_rad) << "row " << k;
    ASSERT_EQ(braked[k].theta_dot_rad_s, fixed[k].theta_dot_rad_s) << "row " << k;
    ASSERT_EQ(braked[k].drive_force_n, fixed[k].drive_force_n) << "row " << k;
    ASSERT_EQ(braked[k].rope_length_m, 1.5) << "row " << k;
  }
}

TEST(CraneSimHoistTrace, HeaderGainsTheHoistColumnsOnlyWithAHoist) {
  std::vector<PlantTraceRow> rows(1);
  rows[0].rope_length_m = 1.25;
  rows[0].hoist_state = Cia402State::kOperationEnabled;
  rows[0].brake_closed = false;
  const std::string a = std::string(ANTISWAY_BINARY_DIR) + "/hoist_trace_without.csv";
  const std::string b = std::string(ANTISWAY_BINARY_DIR) + "/hoist_trace_with.csv";
  ASSERT_TRUE(write_trace_csv(a, rows));
  ASSERT_TRUE(write_trace_csv(b, rows, true));
  std::string line_a, line_b, row_b;
  std::ifstream fa(a), fb(b);
  std::getline(fa, line_a);
  std::getline(fb, line_b);
  std::getline(fb, row_b);
  EXPECT_EQ(line_a,
            "time_s,cart_pos_m,cart_vel_mps,theta_rad,theta_dot_rad_s,drive_force_n,drive_state,"
            "trigger,buttons");
  EXPECT_EQ(line_b,
            line_a + ",rope_length_m,rope_speed_mps,hoist_force_n,hoist_state,brake_closed");
  EXPECT_NE(row_b.find(",1.25,0,0,Operation enabled,0"), std::string::npos) << row_b;
}

std::string issues_of(const std::string& name, const std::string& text) {
  const std::string path = std::string(ANTISWAY_BINARY_DIR) + "/" + name;
  std::ofstream(path) << text;
  try {
    load_sim_scenario(path);
  } catch (const config::ConfigError& e) {
    std::string all;
    for (const auto& i : e.issues()) all += i.to_string() + "\n";
    return all;
  }
  return "";
}

TEST(CraneSimHoistScenario, HoistSectionIsReadStrictly) {
  const std::string dir = std::string(ANTISWAY_BINARY_DIR) + "/";
  std::string issues = issues_of("hoist_unknown_key.yaml",
                                 "hoist:\n"
                                 "  node_id: 4\n"
                                 "  drum_diamter_m: 0.2\n");
  EXPECT_NE(issues.find(dir + "hoist_unknown_key.yaml:3:3: hoist.drum_diamter_m: unknown key"),
            std::string::npos)
      << issues;
  issues = issues_of("hoist_node_clash.yaml",
                     "nodes:\n"
                     "  io: 4\n"
                     "hoist:\n"
                     "  max_rope_length_m: 0.2\n");
  EXPECT_NE(issues.find("hoist.node_id"), std::string::npos) << issues;
  EXPECT_NE(issues.find("hoist.max_rope_length_m"), std::string::npos) << issues;
  issues = issues_of("hoist_fault_without.yaml",
                     "faults:\n"
                     "  - {at_s: 1, node: hoist, kind: silent}\n");
  EXPECT_NE(issues.find("faults[0].node: no hoist"), std::string::npos) << issues;

  const std::string path = dir + "hoist_ok.yaml";
  std::ofstream(path) << "hoist:\n"
                         "  node_id: 5\n"
                         "  initial_rope_length_m: 2.0\n"
                         "  reeving: 2\n"
                         "  max_speed_mps: 0.8\n"
                         "faults:\n"
                         "  - {at_s: 1, node: hoist, kind: emcy, code: 0x5000}\n";
  const SimScenario s = load_sim_scenario(path);
  ASSERT_TRUE(s.hoist.has_value());
  EXPECT_EQ(s.hoist->node, 5);
  EXPECT_EQ(s.hoist->initial_rope_length_m, 2.0);
  EXPECT_EQ(s.hoist->rope_length_at_reference_m, 2.0);
  EXPECT_EQ(s.hoist->reeving, 2u);
  EXPECT_EQ(s.hoist->drive.max_speed_mps, 0.8);
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_EQ(s.faults[0].device, SimDevice::kHoist);
  EXPECT_FALSE(load_sim_scenario(std::string(ANTISWAY_SOURCE_DIR) + "/config/sim/paper.yaml")
                   .hoist.has_value());
}

}  // namespace
}  // namespace antisway::crane_sim
