// antiswayd --commission-only (daemon/app/commission_check): what commissioning writes, read
// back from crane-sim's devices on the in-process bus; the expected objects of a plan against
// CiA 301's object layout written out by hand.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

#include "daemon/app/commission_check.hpp"
#include "daemon/app/daemon_run.hpp"
#include "daemon/config/daemon_config.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway {
namespace {

using app::ReadBack;

// CiA 301: TPDOn's communication object 0x1800 + n - 1, its mapping 0x1A00 + n - 1; predefined
// COB-ID 0x180 + 0x100 (n - 1) + node; bit 31 set = PDO not valid.
TEST(CommissionCheck, ExpectedObjectsFollowTheObjectDictionaryLayout) {
  drivers::NodeCommissioning plan;
  plan.name = "drive";
  plan.node = 5;
  drivers::PdoCommissioning tpdo2;
  tpdo2.direction = drivers::PdoDirection::kTpdo;
  tpdo2.number = 2;
  tpdo2.transmission_type = 1;
  tpdo2.entries = {drivers::canopen::PdoEntry::i32(0x6064, 0)};
  drivers::PdoCommissioning unused_rpdo3;
  unused_rpdo3.direction = drivers::PdoDirection::kRpdo;
  unused_rpdo3.number = 3;
  unused_rpdo3.enabled = false;
  plan.pdos = {tpdo2, unused_rpdo3};
  plan.writes = {{0x605A, 0, 0xFFFE, 2, "quick stop option code"}};
  plan.heartbeat_producer_ms = 100;
  plan.heartbeat_consumers = {{127, 250}};
  plan.mode_of_operation = 10;

  const std::vector<ReadBack> objects = app::expected_objects(plan);
  struct Want {
    std::uint16_t index;
    std::uint8_t sub;
    std::uint32_t value;
  };
  const Want want[] =
      {
          {0x1801, 1, 0x285},       {0x1801, 2, 1},
          {0x1A01, 0, 1},           {0x1A01, 1, 0x60640020},
          {0x1402, 1, 0x80000405u},  // RPDO3 of node 5: 0x400 + 5, invalid
          {0x605A, 0, 0xFFFE},      {0x1017, 0, 100},
          {0x1016, 1, 0x007F00FA},  // consumer: node 127 << 16 | 250 ms
          {0x6061, 0, 10},
      };
  ASSERT_EQ(objects.size(), std::size(want));
  for (std::size_t i = 0; i < objects.size(); ++i) {
    EXPECT_EQ(objects[i].index, want[i].index) << i;
    EXPECT_EQ(objects[i].subindex, want[i].sub) << i;
    EXPECT_EQ(objects[i].written, want[i].value) << i;
  }
  // A COB-ID is compared on the valid bit and the identifier, not on the device's bit 30.
  ReadBack cob = objects[0];
  cob.read_ok = true;
  cob.read = 0x40000285u;
  EXPECT_TRUE(cob.matches());
  cob.read = 0x80000285u;
  EXPECT_FALSE(cob.matches());
  ReadBack value = objects[5];
  value.read_ok = true;
  value.read = 0xFFFF;
  EXPECT_FALSE(value.matches());
}

// crane-sim stepped by the check's own SYNCs, as antiswayd-sim steps it.
class PolledCrane final : public app::SimulatedPlant {
 public:
  explicit PolledCrane(crane_sim::CraneSim& sim) : sim_(sim) {}
  void power_on(std::int64_t now_ns) override { sim_.power_on(static_cast<std::uint64_t>(now_ns)); }
  void poll(std::int64_t now_ns) override { sim_.poll(static_cast<std::uint64_t>(now_ns)); }
  bool failed() const override { return false; }
  void after_tick(std::int64_t, const core::RtCycle&) noexcept override {}

 private:
  crane_sim::CraneSim& sim_;
};

TEST(CommissionCheck, CraneSimReadsBackEverythingAndTheDriveStaysDisabled) {
  const config::DaemonConfig config =
      config::load_daemon_config(ANTISWAY_SOURCE_DIR "/config/sim/daemon-sim.yaml");
  const crane_sim::SimScenario scenario =
      crane_sim::load_sim_scenario(ANTISWAY_SOURCE_DIR "/config/sim/paper.yaml");
  drivers::InprocBus inproc;
  auto daemon_end = inproc.attach("daemon", 1 << 14);
  auto sim_end = inproc.attach("crane-sim", 1 << 14);
  crane_sim::CraneSim sim(*sim_end, scenario, crane_sim::Stepping::kLockstep);
  PolledCrane plant(sim);
  app::CommissionCheckOptions options;
  options.plant = &plant;
  options.bus_load_window_s = 1.0;

  const app::CommissionCheckResult r = app::run_commission_check(config, *daemon_end, options);
  ASSERT_TRUE(r.commissioned);
  EXPECT_TRUE(r.all_read_back());
  // By hand from the configuration: drive TPDO1, TPDO2, RPDO1 (COB-ID, type, count, 2 entries
  // each), 0x1006, 0x1017, 0x1016:01, 0x6061, the derived speed limits 0x607F and 0x6080;
  // inclinometer and I/O module TPDO1 (4 each) + 0x1017. Then the PDOs not used, read back
  // invalid: each of crane-sim's nodes has RPDO1..4 and TPDO1..4, so the drive's RPDO2..4 and
  // TPDO3..4 (5) and the inclinometer's and I/O module's RPDO1..4 and TPDO2..4 (7 each).
  EXPECT_EQ(r.read_back.size(), (15u + 4u + 2u + 5u) + (5u + 7u) + (5u + 7u));
  ASSERT_EQ(r.drive_limits.size(), 3u);
  EXPECT_EQ(r.drive_limits[0].index, 0x6072);
  ASSERT_TRUE(r.drive_limits[0].present);
  EXPECT_EQ(r.drive_limits[0].value, 1000u);  // paper.yaml: drive.max_torque_permille
  // Written from limits.cart_velocity_max_mps = 1.2 m/s with the 1.2 margin: 1.44 m/s is
  // 1.44 * 4096 * 10 / (2 pi 0.05) = 187746.8 increments/s and 1.44 * 10 * 60 / (2 pi 0.05) =
  // 2750.2 rpm.
  ASSERT_TRUE(r.drive_limits[1].present) << r.drive_limits[1].error;
  EXPECT_EQ(r.drive_limits[1].value, 187747u);
  ASSERT_TRUE(r.drive_limits[2].present) << r.drive_limits[2].error;
  EXPECT_EQ(r.drive_limits[2].value, 2750u);
  // The traffic the configuration predicts (README: 52.3 % at 1 Mbit/s), within a few frames.
  EXPECT_NEAR(r.measured_load, r.estimated_load, 0.02);
  EXPECT_NEAR(r.estimated_load, 0.5226, 0.001);
  sim.poll(0);
  // Statusword 0x0250 or 0x0240 by the masks of CiA 402: never enabled.
  EXPECT_EQ(drivers::cia402::decode_state(sim.drive().statusword()),
            drivers::cia402::State::kSwitchOnDisabled);

  std::FILE* out = std::tmpfile();
  app::print_commission_check(r, out);
  std::rewind(out);
  std::string text(1 << 16, '\0');
  text.resize(std::fread(text.data(), 1, text.size(), out));
  std::fclose(out);
  EXPECT_NE(text.find("drive        0x1600:01 written 0x60400010 read 0x60400010 ok"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("drive        0x1401:01 written 0x80000301 read 0x80000301 ok       RPDO2 "
                      "COB-ID (invalid: not used by the daemon)"),
            std::string::npos)
      << text;
  EXPECT_NE(
      text.find(
          "drive: node 1 (drive): scanning for unused PDOs (object 0x1404:01): the device has no "
          "RPDO5"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("50 objects read back, 0 differ"), std::string::npos) << text;
}

}  // namespace
}  // namespace antisway
