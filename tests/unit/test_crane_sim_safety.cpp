// Issue 12, safety on the real bus, against crane-sim's drive on the in-process bus:
//  - a drive that ships extra default PDOs (RPDO2..4 with the controlword, TPDO3..4 synchronous)
//    has them live until the daemon's commissioning invalidates them; afterwards their COB-IDs
//    are silent and a frame on an old RPDO COB-ID does not reach the controlword;
//  - the RPDO deadline (CiA 301: an RPDO's event timer, 0x1400:05) quick-stops the drive
//    (CiA 402 0x6007 = 3) when the master goes silent; without it the drive holds its torque
//    until its master-heartbeat consumer (0x1016) expires;
//  - the drive limits its own speed to 0x6080 (rpm) / 0x607F (increments/s).
// Expected frames and figures come from CiA 301 / 402 and the drive's data sheet (4096
// increments per motor revolution, gear 10:1, wheel radius 0.05 m, so 1 m/s of cart is
// 1 / (2 pi 0.05) * 10 * 60 = 1909.86 motor rpm and 4096 * 10 / (2 pi 0.05) = 130379.7
// increments/s), not from the simulator's code.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "common/config/config_error.hpp"
#include "daemon/config/can_config.hpp"
#include "daemon/config/can_plans.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/devices/commissioning.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::crane_sim {
namespace {

using drivers::CanFrame;

constexpr std::uint64_t kMs = 1'000'000;

SimScenario quiet_scenario(bool extra_pdos = false) {
  SimScenario s = paper_sim_scenario();
  s.buttons.clear();
  s.disturbances.clear();
  s.sensors.cart_velocity.noise_std = 0.0;
  s.sensors.cart_position.noise_std = 0.0;
  s.sensors.theta.noise_std = 0.0;
  s.sensors.theta.delay_samples = 0;
  s.drive.extra_default_pdos = extra_pdos;
  // A payload too light to push the cart (no swing in the figures): the cart is 49.4 kg with
  // 150 N of Coulomb friction and 10 Ns/m.
  s.plant.crane.payload_mass_kg = 1e-3;
  return s;
}

class CraneSimSafety : public ::testing::Test {
 protected:
  void start(const SimScenario& scenario) {
    master_ = bus_.attach("master", 1 << 16);
    sim_ep_ = bus_.attach("crane-sim", 1 << 16);
    sim_ = std::make_unique<CraneSim>(*sim_ep_, scenario, Stepping::kLockstep);
    // crane-sim answers every master frame at once, so blocking SDO transfers complete.
    bus_.set_observer([this](const CanFrame&, const std::string& sender) {
      if (sender == "master") sim_->poll(now_);
    });
    sim_->power_on(now_);
    drain();
  }

  std::vector<CanFrame> send(std::uint32_t id, std::vector<std::uint8_t> data) {
    CanFrame f;
    f.id = id;
    f.len = static_cast<std::uint8_t>(data.size());
    for (std::size_t i = 0; i < data.size(); ++i) f.data[i] = data[i];
    EXPECT_EQ(master_->send(f), drivers::SendResult::kSent);
    return drain();
  }

  std::vector<CanFrame> drain() {
    std::vector<CanFrame> out;
    CanFrame f;
    while (master_->receive(f)) out.push_back(f);
    return out;
  }

  // Expedited SDO download of 1, 2 or 4 bytes to the drive; true if confirmed (0x60).
  bool sdo_write(std::uint16_t index, std::uint8_t sub, std::uint32_t v, int bytes) {
    const std::uint8_t cmd = bytes == 1 ? 0x2F : bytes == 2 ? 0x2B : 0x23;
    for (const CanFrame& r :
         send(0x601, {cmd, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8),
                      sub, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                      static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)})) {
      if (r.id == 0x581) return r.data[0] == 0x60;
    }
    return false;
  }

  // One master cycle: 1 ms passes, RPDO1 (controlword, target torque in per mille), SYNC.
  std::vector<CanFrame> cycle(std::uint16_t controlword, std::int16_t torque_permille) {
    now_ += kMs;
    const auto t = static_cast<std::uint16_t>(torque_permille);
    std::vector<CanFrame> out = send(
        0x201, {static_cast<std::uint8_t>(controlword), static_cast<std::uint8_t>(controlword >> 8),
                static_cast<std::uint8_t>(t), static_cast<std::uint8_t>(t >> 8)});
    for (const CanFrame& f : send(0x080, {})) out.push_back(f);
    return out;
  }

  // The master is silent for 1 ms: only the drive's own clock runs.
  std::vector<CanFrame> silent_ms() {
    now_ += kMs;
    sim_->poll(now_);
    return drain();
  }

  // NMT start, then shutdown / switch on / enable operation over RPDO1, in CST.
  void enable() {
    send(0x000, {0x01, 0x00});
    cycle(0x0006, 0);
    cycle(0x0007, 0);
    cycle(0x000F, 0);
    ASSERT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  }

  static int count(const std::vector<CanFrame>& frames, std::uint32_t id) {
    int n = 0;
    for (const CanFrame& f : frames) n += f.id == id;
    return n;
  }
  static bool has_emcy(const std::vector<CanFrame>& frames, std::uint16_t code, std::uint8_t reg) {
    for (const CanFrame& f : frames) {
      if (f.id == 0x081 && f.len == 8 && f.data[0] == (code & 0xFF) && f.data[1] == (code >> 8) &&
          f.data[2] == reg) {
        return true;
      }
    }
    return false;
  }

  double cart_velocity() const { return sim_->plant_state().cart_vel_mps; }

  drivers::InprocBus bus_;
  std::unique_ptr<drivers::InprocBus::Endpoint> master_, sim_ep_;
  std::unique_ptr<CraneSim> sim_;
  std::uint64_t now_ = 1 * kMs;
};

// --- (a) extra default PDOs -------------------------------------------------------------------

TEST_F(CraneSimSafety, ExtraDefaultPdosAreLiveWithoutCommissioning) {
  start(quiet_scenario(/*extra_pdos=*/true));
  send(0x000, {0x01, 0x01});  // NMT start of the drive alone, nothing configured
  const std::vector<CanFrame> f = cycle(0x0000, 0);
  // Four synchronous TPDOs from the drive per SYNC: 0x181, 0x281, 0x381, 0x481.
  for (std::uint32_t id : {0x181u, 0x281u, 0x381u, 0x481u}) EXPECT_EQ(count(f, id), 1) << id;
  // RPDO2 (0x301: controlword + mode) acts at once: shutdown -> Ready to switch on.
  send(0x301, {0x06, 0x00, 0x0A});
  EXPECT_EQ(sim_->drive().state(), Cia402State::kReadyToSwitchOn);
  // RPDO4 (0x501: controlword + target torque): disable voltage.
  send(0x501, {0x00, 0x00, 0x00, 0x00});
  EXPECT_EQ(sim_->drive().state(), Cia402State::kSwitchOnDisabled);
}

TEST_F(CraneSimSafety, CommissioningSilencesTheExtraPdosAndTheirControlword) {
  start(quiet_scenario(/*extra_pdos=*/true));
  const config::CanConfig can;  // the daemon's defaults: crane-sim's node ids and COB-IDs
  drivers::CommissioningOptions options;
  options.sdo.other_frames = [](const CanFrame&) {};
  const drivers::CommissioningReport r =
      drivers::commission_node(*master_, config::drive_commissioning(can), options);
  ASSERT_TRUE(r.ok) << r.error;
  // RPDO2..4 and TPDO3..4 were valid, RPDO5 / TPDO5 do not exist (four of each on this drive).
  ASSERT_EQ(r.unused_pdos_invalid.size(), 5u);
  for (std::uint16_t index : {0x1401, 0x1402, 0x1403, 0x1802, 0x1803}) {
    EXPECT_NE(sim_->drive().od().at(index, 1).value & 0x80000000, 0) << std::hex << index;
  }
  // The identifiers are kept: 0x300 + 1 for RPDO2 ... 0x480 + 1 for TPDO4.
  EXPECT_EQ(sim_->drive().od().at(0x1401, 1).value, 0x80000301);
  EXPECT_EQ(sim_->drive().od().at(0x1803, 1).value, 0x80000481);
  drain();
  enable();
  for (int i = 0; i < 5; ++i) {
    const std::vector<CanFrame> f = cycle(0x000F, 0);
    EXPECT_EQ(count(f, 0x181), 1);
    EXPECT_EQ(count(f, 0x281), 1);
    EXPECT_EQ(count(f, 0x381), 0);
    EXPECT_EQ(count(f, 0x481), 0);
  }
  // "Disable voltage" on each old RPDO COB-ID: nothing reaches the controlword.
  send(0x301, {0x00, 0x00, 0x0A});
  send(0x401, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00});
  send(0x501, {0x00, 0x00, 0x00, 0x00});
  cycle(0x000F, 0);
  EXPECT_EQ(sim_->drive().od().at(0x6040, 0).value, 0x000F);
  EXPECT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(sim_->drive().counters().rpdos_received, 3u + 5u + 1u);  // only 0x201's
}

TEST_F(CraneSimSafety, WithoutTheScanTheOldRpdoStillWritesTheControlword) {
  // The same commissioning with the scan turned off: the check above would see the difference.
  start(quiet_scenario(/*extra_pdos=*/true));
  drivers::NodeCommissioning plan = config::drive_commissioning(config::CanConfig{});
  plan.invalidate_unused_pdos = false;
  drivers::CommissioningOptions options;
  options.sdo.other_frames = [](const CanFrame&) {};
  ASSERT_TRUE(drivers::commission_node(*master_, plan, options).ok);
  drain();
  enable();
  const std::vector<CanFrame> f = cycle(0x000F, 0);
  EXPECT_EQ(count(f, 0x381), 1);
  EXPECT_EQ(count(f, 0x481), 1);
  send(0x301, {0x00, 0x00, 0x0A});
  EXPECT_EQ(sim_->drive().state(), Cia402State::kSwitchOnDisabled);
}

TEST(CraneSimScenarioKeys, ExtraDefaultPdosFromTheScenarioFile) {
  const std::string path = ::testing::TempDir() + "/extra_pdos.yaml";
  std::ofstream(path) << "drive:\n  extra_default_pdos: true\n";
  EXPECT_TRUE(load_sim_scenario(path).drive.extra_default_pdos);
  EXPECT_FALSE(paper_sim_scenario().drive.extra_default_pdos);
  std::ofstream(path) << "drive:\n  extra_default_pdos: maybe\n";
  try {
    load_sim_scenario(path);
    ADD_FAILURE() << "a non-boolean was accepted";
  } catch (const config::ConfigError& e) {
    ASSERT_EQ(e.issues().size(), 1u);
    EXPECT_EQ(e.issues()[0].key, "drive.extra_default_pdos");
    EXPECT_EQ(e.issues()[0].line, 2);
  }
}

// --- (b) RPDO deadline ------------------------------------------------------------------------

TEST_F(CraneSimSafety, RpdoDeadlineQuickStopsTheDriveWhenTheMasterFallsSilent) {
  start(quiet_scenario());
  sim_->set_free_run_after_ns(5 * kMs);                  // the crane moves on without SYNCs
  ASSERT_TRUE(sdo_write(0x1400, 5, 20, 2));              // RPDO1 deadline 20 ms
  EXPECT_EQ(sim_->drive().od().at(0x6007, 0).value, 3);  // abort connection: quick stop
  enable();
  for (int i = 0; i < 500; ++i) cycle(0x000F, 400);  // 400 N, beyond the 150 N of friction
  const double v0 = cart_velocity();
  ASSERT_GT(v0, 0.5);
  const std::uint64_t last_rpdo = now_;
  // Up to the deadline the drive keeps its last command.
  while (now_ < last_rpdo + 20 * kMs) {
    const std::vector<CanFrame> f = silent_ms();
    EXPECT_EQ(count(f, 0x081), 0);
    EXPECT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  }
  // 1 ms later: EMCY 0x8250 (CiA 301: RPDO timeout), error register generic | communication
  // (0x11), and the quick stop of 0x6007 = 3.
  const std::vector<CanFrame> f = silent_ms();
  EXPECT_TRUE(has_emcy(f, 0x8250, 0x11));
  EXPECT_EQ(sim_->drive().state(), Cia402State::kQuickStopActive);
  EXPECT_EQ(sim_->drive().counters().rpdo_timeouts, 1u);
  // The quick stop ramp (0x6085: 5 m/s^2) stops the cart in v0 / 5 s; with 0x605A = 2 the drive
  // then passes to Switch on disabled.
  const std::uint64_t stop_start = now_;
  while (sim_->drive().state() == Cia402State::kQuickStopActive && now_ < stop_start + 3000 * kMs) {
    silent_ms();
  }
  EXPECT_EQ(sim_->drive().state(), Cia402State::kSwitchOnDisabled);
  EXPECT_LE(static_cast<double>(now_ - stop_start) * 1e-9, v0 / 5.0 + 0.1);
  EXPECT_LT(std::abs(cart_velocity()), 0.02);
}

TEST_F(CraneSimSafety, WithoutTheDeadlineTheDriveHoldsItsTorqueUntilTheHeartbeatConsumer) {
  start(quiet_scenario());
  sim_->set_free_run_after_ns(5 * kMs);
  ASSERT_TRUE(sdo_write(0x1016, 1, (0x7Fu << 16) | 200u, 4));  // master heartbeat, 200 ms
  enable();
  for (int i = 0; i < 500; ++i) {
    cycle(0x000F, 400);
    if (i % 100 == 0) send(0x77F, {0x05});
  }
  send(0x77F, {0x05});
  const std::uint64_t last_heartbeat = now_;
  const double v0 = cart_velocity();
  while (now_ + kMs < last_heartbeat + 200 * kMs) {
    silent_ms();
    ASSERT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled) << (now_ - last_heartbeat);
    EXPECT_EQ(sim_->drive().last_force_n(), 400.0);  // the last torque, held
  }
  EXPECT_GT(cart_velocity(), v0);  // still accelerating
  silent_ms();
  silent_ms();
  EXPECT_EQ(sim_->drive().state(), Cia402State::kFault);
  EXPECT_EQ(sim_->drive().od().at(0x603F, 0).value, 0x8130);
}

TEST_F(CraneSimSafety, AbortConnectionOptionFaultSignal) {
  start(quiet_scenario());
  ASSERT_TRUE(sdo_write(0x6007, 0, 1, 2));  // 1: fault signal
  ASSERT_TRUE(sdo_write(0x1400, 5, 10, 2));
  enable();
  for (int i = 0; i < 12; ++i) silent_ms();
  EXPECT_EQ(sim_->drive().state(), Cia402State::kFault);
  EXPECT_EQ(sim_->drive().od().at(0x603F, 0).value, 0x8250);
  cycle(0x0080, 0);  // fault reset (bit 7 rising): a new controlword is acted on again
  EXPECT_EQ(sim_->drive().state(), Cia402State::kSwitchOnDisabled);
}

TEST_F(CraneSimSafety, AbortConnectionOptionDisableVoltageIgnoresTheStaleControlword) {
  start(quiet_scenario());
  ASSERT_TRUE(sdo_write(0x6007, 0, 2, 2));  // 2: disable voltage command
  ASSERT_TRUE(sdo_write(0x1400, 5, 10, 2));
  enable();
  for (int i = 0; i < 12; ++i) silent_ms();
  EXPECT_EQ(sim_->drive().state(), Cia402State::kSwitchOnDisabled);
  cycle(0x0006, 0);  // shutdown from the master again
  EXPECT_EQ(sim_->drive().state(), Cia402State::kReadyToSwitchOn);
}

TEST_F(CraneSimSafety, RpdoDeadlineIsArmedOnlyByAnRpdo) {
  start(quiet_scenario());
  ASSERT_TRUE(sdo_write(0x1400, 5, 10, 2));
  send(0x000, {0x01, 0x00});
  for (int i = 0; i < 50; ++i) EXPECT_EQ(count(silent_ms(), 0x081), 0);  // none received yet
  EXPECT_EQ(sim_->drive().counters().rpdo_timeouts, 0u);
}

// --- (c) the drive's own speed limit ----------------------------------------------------------

TEST_F(CraneSimSafety, DriveLimitsItsSpeedInTorqueModeTo0x6080) {
  start(quiet_scenario());
  ASSERT_TRUE(sdo_write(0x6080, 0, 1910, 4));  // 1910 rpm = 1.00007 m/s of cart
  enable();
  double v_max = 0.0;
  for (int i = 0; i < 3000; ++i) {
    cycle(0x000F, 600);  // 600 N: 9 m/s^2 on 49.4 kg, 27 m/s after 3 s without the limit
    v_max = std::max(v_max, cart_velocity());
  }
  EXPECT_LE(v_max, 1.0001);
  EXPECT_GT(cart_velocity(), 0.9);  // held near the limit, the friction taken by the limiter
  EXPECT_NE(sim_->drive().statusword() & 0x0800, 0);  // bit 11: internal limit active
}

TEST_F(CraneSimSafety, DriveClampsItsVelocityTargetTo0x607F) {
  start(quiet_scenario());
  ASSERT_TRUE(sdo_write(0x6060, 0, 9, 1));           // CSV
  ASSERT_TRUE(sdo_write(0x607F, 0, 130380, 4));      // 1.000002 m/s
  ASSERT_TRUE(sdo_write(0x60FF, 0, 2 * 130380, 4));  // target 2 m/s
  send(0x000, {0x01, 0x00});
  for (std::uint16_t cw : {0x0006, 0x0007, 0x000F}) cycle(cw, 0);
  ASSERT_EQ(sim_->drive().state(), Cia402State::kOperationEnabled);
  for (int i = 0; i < 3000; ++i) cycle(0x000F, 0);
  EXPECT_NEAR(cart_velocity(), 1.0, 0.02);
}

}  // namespace
}  // namespace antisway::crane_sim

namespace antisway::crane_sim {
namespace {

// Catch-up on late SYNCs (set_catch_up_on_sync): the plant's time is the SYNC grid's, whatever
// the SYNCs' lateness. SYNCs at 1, 2, 3 ms step once each; one at 6.3 ms (slots 4 and 5 missed)
// steps three times; one at 7.0 ms once; one at 8.9 ms (0.9 ms late, in its own slot) once; one
// at 9.0 ms once. 1 + 1 + 1 + 3 + 1 + 1 + 1 = 9 periods of physics for the slots 0 to 8.
TEST_F(CraneSimSafety, LateSyncsStepThroughTheirMissedPeriods) {
  start(quiet_scenario());
  sim_->set_catch_up_on_sync(true);
  const double period_s = sim_->period_s();
  ASSERT_DOUBLE_EQ(period_s, 0.001);
  struct At {
    std::uint64_t ns;
    std::uint64_t steps_after;
  };
  const At syncs[] = {{1 * kMs, 1}, {2 * kMs, 2},           {3 * kMs, 3}, {6 * kMs + 300'000, 6},
                      {7 * kMs, 7}, {8 * kMs + 900'000, 8}, {9 * kMs, 9}};
  for (const At& a : syncs) {
    now_ = a.ns;
    send(0x080, {});
    EXPECT_EQ(sim_->counters().steps, a.steps_after) << "SYNC at " << a.ns << " ns";
  }
  EXPECT_EQ(sim_->counters().catch_up_steps, 2u);
  EXPECT_NEAR(sim_->time_s(), 9 * period_s, 1e-12);
}

// Without it (the default), one step per SYNC, however late.
TEST_F(CraneSimSafety, WithoutCatchUpEverySyncStepsOnce) {
  start(quiet_scenario());
  for (const std::uint64_t ns : {1 * kMs, 2 * kMs, 9 * kMs, 9 * kMs + 100'000}) {
    now_ = ns;
    send(0x080, {});
  }
  EXPECT_EQ(sim_->counters().steps, 4u);
  EXPECT_EQ(sim_->counters().catch_up_steps, 0u);
}

}  // namespace
}  // namespace antisway::crane_sim
