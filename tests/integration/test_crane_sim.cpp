// crane-sim over the in-process bus, seen from a master endpoint: boot-up, NMT, SDO on the real
// object dictionaries, the CiA 402 state machine, lockstep PDO counts, physics in CST and CSV,
// master heartbeat loss, fault injection and external buttons. Expected frames and statuswords
// are written out from CiA 301 / CiA 402; the physics is checked against the momentum balance.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "drivers/can/inproc_bus.hpp"
#include "tests/common/crane_sim_master.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::crane_sim {
namespace {

using drivers::CanFrame;
using Bytes = std::array<std::uint8_t, 8>;

constexpr std::uint64_t kMs = 1'000'000;

SimScenario quiet_scenario() {
  SimScenario s = paper_sim_scenario();
  s.buttons.clear();
  s.disturbances.clear();
  s.sensors.cart_velocity.noise_std = 0.0;
  s.sensors.theta.noise_std = 0.0;
  return s;
}

class CraneSimTest : public CraneSimMaster {
 protected:
  void sdo_write_u16(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint16_t v) {
    const Bytes resp =
        sdo(node, {0x2B, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8),
                   sub, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8), 0, 0});
    ASSERT_EQ(resp[0], 0x60) << std::hex << "write 0x" << index << " refused, abort 0x"
                             << (resp[4] | resp[5] << 8 | resp[6] << 16 | resp[7] << 24);
  }

  void sdo_write_u32(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
    const Bytes resp =
        sdo(node, {0x23, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8),
                   sub, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                   static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
    ASSERT_EQ(resp[0], 0x60) << std::hex << "write 0x" << index << " sub " << int(sub)
                             << " refused, abort 0x"
                             << (resp[4] | resp[5] << 8 | resp[6] << 16 | resp[7] << 24);
  }

  void sdo_write_u8(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint8_t v) {
    const Bytes resp = sdo(node, {0x2F, static_cast<std::uint8_t>(index),
                                  static_cast<std::uint8_t>(index >> 8), sub, v, 0, 0, 0});
    ASSERT_EQ(resp[0], 0x60) << std::hex << "write 0x" << index << " refused";
  }

  std::uint16_t statusword_by_sdo() {
    const Bytes r = sdo(1, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0});
    EXPECT_EQ(r[0], 0x4B);  // expedited upload, two bytes
    return static_cast<std::uint16_t>(r[4] | (r[5] << 8));
  }

  std::vector<CanFrame> sync() { return round_trip(0x080, {}); }

  void nmt_start_all() { round_trip(0x000, {0x01, 0x00}); }

  // Operation enabled through the controlword over SDO.
  void enable_drive() {
    sdo_write_u16(1, 0x6040, 0, 0x0006);
    sdo_write_u16(1, 0x6040, 0, 0x0007);
    sdo_write_u16(1, 0x6040, 0, 0x000F);
    ASSERT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  }
};

TEST_F(CraneSimTest, EachNodeSendsItsBootUpMessage) {
  start(quiet_scenario());
  ASSERT_EQ(frames_.size(), 3u);
  for (std::uint32_t node = 1; node <= 3; ++node) {
    const CanFrame* f = find(frames_, 0x700 + node);
    ASSERT_NE(f, nullptr) << "node " << node;
    EXPECT_EQ(f->len, 1);
    EXPECT_EQ(f->data[0], 0x00);  // boot-up
  }
  EXPECT_EQ(sim_->drive().nmt_state(), NmtState::kPreOperational);
}

TEST_F(CraneSimTest, HeartbeatsReportPreOperationalThenOperational) {
  start(quiet_scenario());
  now_ += 100 * kMs;  // 0x1017 default 100 ms
  sim_->poll(now_);
  std::vector<CanFrame> f = drain();
  ASSERT_EQ(count(f, 0x702), 1);
  EXPECT_EQ(find(f, 0x702)->data[0], 0x7F);
  nmt_start_all();
  now_ += 100 * kMs;
  sim_->poll(now_);
  f = drain();
  ASSERT_EQ(count(f, 0x701), 1);
  EXPECT_EQ(find(f, 0x701)->data[0], 0x05);
}

TEST_F(CraneSimTest, SdoOnTheRealDictionaries) {
  start(quiet_scenario());
  // Device types: CiA 402 servo (0x00020192), CiA 410 (0x0001019A), CiA 401 (0x00010191).
  EXPECT_EQ(sdo(1, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  EXPECT_EQ(sdo(2, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x43, 0x00, 0x10, 0x00, 0x9A, 0x01, 0x01, 0x00}));
  EXPECT_EQ(sdo(3, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x43, 0x00, 0x10, 0x00, 0x91, 0x01, 0x01, 0x00}));
  // Inclinometer resolution 0x6000 = 10 (0.01 deg), u16.
  EXPECT_EQ(sdo(2, {0x40, 0x00, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x4B, 0x00, 0x60, 0x00, 10, 0, 0, 0}));
  // Segmented upload of the drive's device name, "crane-sim CiA 402 drive" (23 bytes).
  EXPECT_EQ(sdo(1, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x41, 0x08, 0x10, 0x00, 23, 0, 0, 0}));
  EXPECT_EQ(sdo(1, {0x60, 0, 0, 0, 0, 0, 0, 0}), (Bytes{0x00, 'c', 'r', 'a', 'n', 'e', '-', 's'}));
  EXPECT_EQ(sdo(1, {0x70, 0, 0, 0, 0, 0, 0, 0}), (Bytes{0x10, 'i', 'm', ' ', 'C', 'i', 'A', ' '}));
  EXPECT_EQ(sdo(1, {0x60, 0, 0, 0, 0, 0, 0, 0}), (Bytes{0x00, '4', '0', '2', ' ', 'd', 'r', 'i'}));
  EXPECT_EQ(sdo(1, {0x70, 0, 0, 0, 0, 0, 0, 0}), (Bytes{0x1B, 'v', 'e', 0, 0, 0, 0, 0}));
}

TEST_F(CraneSimTest, SdoAbortCodesOfTheDrive) {
  start(quiet_scenario());
  // Unknown object 0x2FFF.
  EXPECT_EQ(sdo(1, {0x40, 0xFF, 0x2F, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0xFF, 0x2F, 0x00, 0x00, 0x00, 0x02, 0x06}));
  // Identity 0x1018 has sub-indices 0..4 only.
  EXPECT_EQ(sdo(1, {0x40, 0x18, 0x10, 0x05, 0, 0, 0, 0}),
            (Bytes{0x80, 0x18, 0x10, 0x05, 0x11, 0x00, 0x09, 0x06}));
  // TPDO communication sub 4 is reserved (absent).
  EXPECT_EQ(sdo(1, {0x40, 0x00, 0x18, 0x04, 0, 0, 0, 0}),
            (Bytes{0x80, 0x00, 0x18, 0x04, 0x11, 0x00, 0x09, 0x06}));
  // Statusword is read-only.
  EXPECT_EQ(sdo(1, {0x2B, 0x41, 0x60, 0x00, 0x0F, 0x00, 0, 0}),
            (Bytes{0x80, 0x41, 0x60, 0x00, 0x02, 0x00, 0x01, 0x06}));
  // Controlword written with four bytes.
  EXPECT_EQ(sdo(1, {0x23, 0x40, 0x60, 0x00, 0x06, 0x00, 0, 0}),
            (Bytes{0x80, 0x40, 0x60, 0x00, 0x10, 0x00, 0x07, 0x06}));
  // Mode 1 (profile position) is not supported: invalid value.
  EXPECT_EQ(sdo(1, {0x2F, 0x60, 0x60, 0x00, 0x01, 0, 0, 0}),
            (Bytes{0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}));
  // Nine mapped objects (max 8): value too high.
  EXPECT_EQ(sdo(1, {0x2F, 0x00, 0x16, 0x00, 9, 0, 0, 0}),
            (Bytes{0x80, 0x00, 0x16, 0x00, 0x31, 0x00, 0x09, 0x06}));
  // Rated torque 0 (min 1): value too low.
  EXPECT_EQ(sdo(1, {0x23, 0x76, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0x76, 0x60, 0x00, 0x32, 0x00, 0x09, 0x06}));
  // Mapping of a valid PDO cannot change: unsupported access 0x06010000.
  EXPECT_EQ(sdo(1, {0x2F, 0x00, 0x16, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0x00, 0x16, 0x00, 0x00, 0x00, 0x01, 0x06}));
  // Toggle error and unknown command specifier.
  sdo(1, {0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0});
  EXPECT_EQ(sdo(1, {0x70, 0, 0, 0, 0, 0, 0, 0}),
            (Bytes{0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05}));
  EXPECT_EQ(sdo(1, {0xE0, 0x41, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x80, 0x41, 0x60, 0x00, 0x01, 0x00, 0x04, 0x05}));
}

TEST_F(CraneSimTest, Cia402SequenceGivesTheStatuswords) {
  start(quiet_scenario());
  // Statusword bits: 0 ready to switch on, 1 switched on, 2 operation enabled, 3 fault,
  // 4 voltage enabled, 5 quick stop, 6 switch on disabled, 9 remote, 10 target reached,
  // 12 drive follows the command value (CSV/CST).
  EXPECT_EQ(statusword_by_sdo(), 0x0250);  // switch on disabled
  sdo_write_u16(1, 0x6040, 0, 0x0006);     // shutdown
  EXPECT_EQ(statusword_by_sdo(), 0x0231);  // ready to switch on
  sdo_write_u16(1, 0x6040, 0, 0x0007);     // switch on
  EXPECT_EQ(statusword_by_sdo(), 0x0233);  // switched on
  sdo_write_u16(1, 0x6040, 0, 0x000F);     // enable operation
  // Operation enabled, CST with target torque 0 reached: 0x0237 | 0x0400 | 0x1000.
  EXPECT_EQ(statusword_by_sdo(), 0x1637);
  sdo_write_u16(1, 0x6040, 0, 0x0007);  // disable operation
  EXPECT_EQ(statusword_by_sdo(), 0x0233);
  sdo_write_u16(1, 0x6040, 0, 0x000F);
  sdo_write_u16(1, 0x6040, 0, 0x0002);  // quick stop, at rest: ends in switch on disabled
  EXPECT_EQ(sim_->drive().state(), Cia402State::kQuickStopActive);
  EXPECT_EQ(statusword_by_sdo() & 0x006F, 0x0007);
  sync();
  EXPECT_EQ(statusword_by_sdo(), 0x0250);
  // Ready to switch on then disable voltage.
  sdo_write_u16(1, 0x6040, 0, 0x0006);
  sdo_write_u16(1, 0x6040, 0, 0x0000);
  EXPECT_EQ(statusword_by_sdo(), 0x0250);
  // Switch on + enable operation from ready to switch on: transitions 3 + 4.
  sdo_write_u16(1, 0x6040, 0, 0x0006);
  sdo_write_u16(1, 0x6040, 0, 0x000F);
  EXPECT_EQ(statusword_by_sdo(), 0x1637);
}

TEST_F(CraneSimTest, FaultResetOnRisingEdgeOfBit7) {
  start(quiet_scenario());
  enable_drive();
  sim_->drive().raise_fault(0x2310, 0x02);
  EXPECT_EQ(statusword_by_sdo(), 0x0218);  // fault, voltage enabled, remote
  // 0x603F holds the error code.
  EXPECT_EQ(sdo(1, {0x40, 0x3F, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x4B, 0x3F, 0x60, 0x00, 0x10, 0x23, 0, 0}));
  sdo_write_u16(1, 0x6040, 0, 0x000F);  // no effect in fault
  EXPECT_EQ(statusword_by_sdo(), 0x0218);
  send(0x601, {0x2B, 0x40, 0x60, 0x00, 0x80, 0x00, 0, 0});  // rising edge of bit 7
  sim_->poll(now_);
  const std::vector<CanFrame> f = drain();
  // Error reset EMCY: code 0, register 0.
  const CanFrame* emcy = find(f, 0x81);
  ASSERT_NE(emcy, nullptr);
  EXPECT_EQ(emcy->data, (Bytes{0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(statusword_by_sdo(), 0x0250);
  // Bit 7 held high is not a new edge.
  sim_->drive().raise_fault(0x2310, 0x02);
  sdo_write_u16(1, 0x6040, 0, 0x0080);
  EXPECT_EQ(statusword_by_sdo(), 0x0218);
}

TEST_F(CraneSimTest, LockstepGivesOneTpdoPerSyncOnceOperational) {
  start(quiet_scenario());
  std::vector<CanFrame> all;
  for (int i = 0; i < 20; ++i) {
    for (const CanFrame& f : sync()) all.push_back(f);
  }
  EXPECT_TRUE(all.empty()) << "PDOs before NMT start";
  EXPECT_EQ(sim_->counters().steps, 20u);  // the physics runs regardless
  nmt_start_all();
  constexpr int kSyncs = 57;
  for (int i = 0; i < kSyncs; ++i) {
    for (const CanFrame& f : sync()) all.push_back(f);
  }
  EXPECT_EQ(count(all, 0x181), kSyncs);
  EXPECT_EQ(count(all, 0x281), kSyncs);
  EXPECT_EQ(count(all, 0x182), kSyncs);
  EXPECT_EQ(count(all, 0x183), kSyncs);
  EXPECT_EQ(all.size(), 4u * kSyncs);
  // Layouts: 0x181 statusword u16 + velocity i32 (6 bytes), 0x281 position i32 + torque i16,
  // 0x182 slope i16, 0x183 one input byte.
  EXPECT_EQ(find(all, 0x181)->len, 6);
  EXPECT_EQ(find(all, 0x281)->len, 6);
  EXPECT_EQ(find(all, 0x182)->len, 2);
  EXPECT_EQ(find(all, 0x183)->len, 1);
  const CanFrame* tpdo1 = find(all, 0x181);
  EXPECT_EQ(tpdo1->data[0] | (tpdo1->data[1] << 8), 0x0250);
  // NMT stop: no PDOs.
  round_trip(0x000, {0x02, 0x01});
  EXPECT_EQ(count(sync(), 0x181), 0);
}

TEST_F(CraneSimTest, TransmissionTypeEveryThirdSync) {
  start(quiet_scenario());
  sdo_write_u8(2, 0x1800, 2, 3);
  nmt_start_all();
  int n = 0;
  for (int i = 0; i < 30; ++i) n += count(sync(), 0x182);
  EXPECT_EQ(n, 10);
}

// Total horizontal momentum P = (mc + mp) x' + mp l th' cos th obeys
// dP/dt = F - Cc x' - F_coulomb, so P(T) = (F - Fc) T - Cc (x(T) - x(0)) while the cart slides
// forward: the drive's torque must reach the cart as torque * gear / radius.
TEST_F(CraneSimTest, ConstantTorqueInCstAcceleratesAsForceOverMassPredicts) {
  SimScenario s = quiet_scenario();
  start(s);
  nmt_start_all();
  enable_drive();
  // RPDO1 (controlword, target torque): 400 per mille = 400 N with the default scaling.
  send(0x201, {0x0F, 0x00, 0x90, 0x01});
  sim_->poll(now_);
  drain();
  EXPECT_DOUBLE_EQ(sim_->drive().newton_per_permille(), 1.0);
  constexpr int kSteps = 500;
  std::vector<CanFrame> last;
  for (int i = 0; i < kSteps; ++i) last = sync();
  // The RPDO took effect at the first SYNC after it (synchronous RPDO).
  const double t = kSteps * 0.001;
  const sim::PlantState& x = sim_->plant_state();
  const auto& c = s.plant.crane;
  const double momentum =
      (c.cart_mass_kg + c.payload_mass_kg) * x.cart_vel_mps +
      c.payload_mass_kg * c.rope_length_m * x.theta_dot_rad_s * std::cos(x.theta_rad);
  const double expected =
      (400.0 - s.plant.coulomb_sliding_n) * t - c.cart_viscous_friction_ns_per_m * x.cart_pos_m;
  EXPECT_NEAR(momentum, expected, 1e-3 * expected);
  // Rough check on the average acceleration with the payload: (F - Fc) / (mc + mp).
  EXPECT_NEAR(x.cart_pos_m, 0.5 * (250.0 / 59.4) * t * t, 0.15 * 0.5 * (250.0 / 59.4) * t * t);
  // What the master reads: torque actual 400, velocity in increments/s, position in increments.
  const CanFrame* tpdo2 = find(last, 0x281);
  ASSERT_NE(tpdo2, nullptr);
  EXPECT_EQ(static_cast<std::int16_t>(tpdo2->data[4] | (tpdo2->data[5] << 8)), 400);
  const double per_m = 4096.0 * 10.0 / (2.0 * M_PI * 0.05);
  const auto pos = static_cast<std::int32_t>(tpdo2->data[0] | (tpdo2->data[1] << 8) |
                                             (tpdo2->data[2] << 16) | (tpdo2->data[3] << 24));
  EXPECT_NEAR(pos, x.cart_pos_m * per_m, 1.0);
  const CanFrame* tpdo1 = find(last, 0x181);
  const auto vel = static_cast<std::int32_t>(tpdo1->data[2] | (tpdo1->data[3] << 8) |
                                             (tpdo1->data[4] << 16) | (tpdo1->data[5] << 24));
  EXPECT_NEAR(vel, x.cart_vel_mps * per_m, 1.0);
}

TEST_F(CraneSimTest, RemappedRpdoDrivesCsvVelocityLoop) {
  start(quiet_scenario());
  // CiA 301 procedure: invalidate, clear the mapping, map, set the count, validate.
  sdo_write_u32(1, 0x1400, 1, 0x80000201);
  sdo_write_u8(1, 0x1600, 0, 0);
  sdo_write_u32(1, 0x1600, 1, 0x60400010);
  sdo_write_u32(1, 0x1600, 2, 0x60FF0020);
  sdo_write_u32(1, 0x1600, 3, 0x60B20010);
  sdo_write_u8(1, 0x1600, 0, 3);
  sdo_write_u32(1, 0x1400, 1, 0x00000201);
  sdo_write_u8(1, 0x6060, 0, 9);
  // 0x6061 follows.
  EXPECT_EQ(sdo(1, {0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}),
            (Bytes{0x4F, 0x61, 0x60, 0x00, 9, 0, 0, 0}));
  nmt_start_all();
  enable_drive();
  // 0.5 m/s in increments/s.
  const double per_m = 4096.0 * 10.0 / (2.0 * M_PI * 0.05);
  const auto v = static_cast<std::int32_t>(std::lround(0.5 * per_m));
  send(0x201, {0x0F, 0x00, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
               static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24), 0, 0});
  sim_->poll(now_);
  for (int i = 0; i < 3000; ++i) sync();
  EXPECT_NEAR(sim_->plant_state().cart_vel_mps, 0.5, 0.01);
  // Target reached (bit 10) and following the command (bit 12).
  EXPECT_EQ(statusword_by_sdo(), 0x1637);
  // The old 4-byte RPDO is now too short: EMCY 0x8210, once.
  send(0x201, {0x0F, 0x00, 0x00, 0x00});
  send(0x201, {0x0F, 0x00, 0x00, 0x00});
  sim_->poll(now_);
  const std::vector<CanFrame> f = drain();
  ASSERT_EQ(count(f, 0x81), 1);
  EXPECT_EQ(find(f, 0x81)->data[0], 0x10);
  EXPECT_EQ(find(f, 0x81)->data[1], 0x82);
}

TEST_F(CraneSimTest, HaltStopsTheCart) {
  start(quiet_scenario());
  sdo_write_u8(1, 0x6060, 0, 9);
  sdo_write_u32(1, 0x1400, 1, 0x80000201);
  sdo_write_u8(1, 0x1600, 0, 0);
  sdo_write_u32(1, 0x1600, 2, 0x60FF0020);
  sdo_write_u8(1, 0x1600, 0, 2);
  sdo_write_u32(1, 0x1400, 1, 0x201);
  nmt_start_all();
  enable_drive();
  send(0x201, {0x0F, 0x00, 0x00, 0xFF, 0x00, 0x00});  // 65280 increments/s, about 0.5 m/s
  sim_->poll(now_);
  for (int i = 0; i < 1500; ++i) sync();
  ASSERT_GT(sim_->plant_state().cart_vel_mps, 0.4);
  send(0x201, {0x0F, 0x01, 0x00, 0xFF, 0x00, 0x00});  // halt (bit 8)
  sim_->poll(now_);
  for (int i = 0; i < 2000; ++i) sync();
  EXPECT_LT(std::abs(sim_->plant_state().cart_vel_mps), 0.01);
  // Operation enabled, target reached, not following the command while halted.
  EXPECT_EQ(statusword_by_sdo(), 0x0637);
}

TEST_F(CraneSimTest, MasterHeartbeatLossFaultsTheDriveWithinTheConsumerTime) {
  start(quiet_scenario());
  // Consume master node 0x7F's heartbeat with 100 ms.
  sdo_write_u32(1, 0x1016, 1, (0x7Fu << 16) | 100u);
  nmt_start_all();
  enable_drive();
  for (int ms = 0; ms <= 50; ms += 10) {
    now_ = (10 + ms) * kMs;
    round_trip(0x77F, {0x05});
  }
  const std::uint64_t last_heartbeat = now_;
  now_ = last_heartbeat + 99 * kMs;
  sim_->poll(now_);
  std::vector<CanFrame> f = drain();
  EXPECT_EQ(count(f, 0x81), 0);
  EXPECT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  now_ = last_heartbeat + 101 * kMs;
  sim_->poll(now_);
  f = drain();
  // EMCY 0x8130 (heartbeat error), error register generic | communication = 0x11.
  const CanFrame* emcy = find(f, 0x81);
  ASSERT_NE(emcy, nullptr);
  EXPECT_EQ(emcy->data, (Bytes{0x30, 0x81, 0x11, 0, 0, 0, 0, 0}));
  EXPECT_EQ(sim_->drive().state(), Cia402State::kFault);
  // CiA 301 0x1029 default: to pre-operational; SDO still answers.
  EXPECT_EQ(sim_->drive().nmt_state(), NmtState::kPreOperational);
  EXPECT_EQ(statusword_by_sdo(), 0x0218);
  EXPECT_EQ(sim_->drive().last_force_n(), 0.0);
}

TEST_F(CraneSimTest, FaultInjectionFromTheScenario) {
  SimScenario s = quiet_scenario();
  s.initial_state.theta_rad = 0.1;
  s.faults = {
      {0.0105, std::numeric_limits<double>::infinity(), SimDevice::kDrive, FaultKind::kEmcy, 0x2310,
       0x02},
      {0.0205, 0.0305, SimDevice::kIo, FaultKind::kSilent, 0, 0},
      {0.0, 0.2005, SimDevice::kInclinometer, FaultKind::kFrozenSensor, 0, 0},
  };
  start(s);
  nmt_start_all();
  enable_drive();
  std::vector<std::vector<CanFrame>> per_sync;
  for (int i = 0; i < 300; ++i) per_sync.push_back(sync());
  // EMCY 0x2310 with register generic | current (0x03) at the step that passes 10.5 ms.
  int emcy_at = -1;
  for (int i = 0; i < 300; ++i) {
    if (const CanFrame* e = find(per_sync[i], 0x81)) {
      emcy_at = i;
      EXPECT_EQ(e->data, (Bytes{0x10, 0x23, 0x03, 0, 0, 0, 0, 0}));
    }
  }
  EXPECT_EQ(emcy_at, 11);
  EXPECT_EQ(sim_->drive().state(), Cia402State::kFault);
  // The I/O module is silent for the steps at 21..30 ms.
  for (int i = 0; i < 300; ++i) {
    EXPECT_EQ(count(per_sync[i], 0x183), (i >= 21 && i <= 30) ? 0 : 1) << "SYNC " << i;
  }
  // Frozen inclinometer: 0.1 rad = 5.7296 deg = 573 counts of 0.01 deg, held until 200 ms.
  for (int i = 0; i < 200; ++i) {
    const CanFrame* incl = find(per_sync[i], 0x182);
    ASSERT_NE(incl, nullptr);
    EXPECT_EQ(static_cast<std::int16_t>(incl->data[0] | (incl->data[1] << 8)), 573) << i;
  }
  // Afterwards it follows the swing (theta has fallen well below 0.1 rad by 0.29 s).
  const CanFrame* incl = find(per_sync[299], 0x182);
  const auto slope = static_cast<std::int16_t>(incl->data[0] | (incl->data[1] << 8));
  const double theta_delayed_deg = slope * 0.01;
  EXPECT_LT(theta_delayed_deg, 5.0);
}

TEST_F(CraneSimTest, ButtonsFromTimelineAndFromExternalFrames) {
  SimScenario s = quiet_scenario();
  s.buttons = {{false, 0.0045, 0.0095}};  // backward (bit 1) from 4.5 to 9.5 ms
  start(s);
  nmt_start_all();
  std::vector<std::uint8_t> inputs;
  for (int i = 0; i < 12; ++i) inputs.push_back(find(sync(), 0x183)->data[0]);
  // The TPDO after SYNC i reports the state at (i + 1) ms, as the sensors do.
  EXPECT_EQ(inputs, (std::vector<std::uint8_t>{0, 0, 0, 0, 2, 2, 2, 2, 2, 0, 0, 0}));
  // cansend vcan0 203#01: forward pressed until released with 203#00.
  round_trip(0x203, {0x01});
  EXPECT_EQ(find(sync(), 0x183)->data[0], 0x01);
  EXPECT_EQ(find(sync(), 0x183)->data[0], 0x01);
  round_trip(0x203, {0x00});
  EXPECT_EQ(find(sync(), 0x183)->data[0], 0x00);
  // Someone else's frame on 0x183 is ignored and counted.
  round_trip(0x183, {0x01});
  EXPECT_EQ(find(sync(), 0x183)->data[0], 0x00);
  EXPECT_EQ(sim_->counters().foreign_tpdo_frames, 1u);
}

TEST_F(CraneSimTest, NmtResetNodeRestoresDefaultsAndBootsAgain) {
  start(quiet_scenario());
  sdo_write_u16(1, 0x1017, 0, 500);
  sdo_write_u16(1, 0x6040, 0, 0x0006);
  const std::vector<CanFrame> f = round_trip(0x000, {0x81, 0x01});
  ASSERT_EQ(count(f, 0x701), 1);
  EXPECT_EQ(find(f, 0x701)->data[0], 0x00);
  EXPECT_EQ(sdo(1, {0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0}),
            (Bytes{0x4B, 0x17, 0x10, 0x00, 100, 0, 0, 0}));
  EXPECT_EQ(statusword_by_sdo(), 0x0250);
}

}  // namespace
}  // namespace antisway::crane_sim
