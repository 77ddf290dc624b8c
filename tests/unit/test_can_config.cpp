// The CAN configuration: the template and the crane-sim file load; bad files name line and key;
// the commissioning plans are the CiA 301 / CiA 402 objects written out by hand; the bus load is
// the worst-case frame length counted bit by bit; and the crane-sim file commissions crane-sim.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "daemon/config/can_bus_load.hpp"
#include "daemon/config/can_config.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/config/controller_config.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/devices/drive_scaling.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway::config {
namespace {

using drivers::NodeCommissioning;
using drivers::PdoCommissioning;
using drivers::PdoDirection;

std::string write_temp(const std::string& text) {
  char name[] = "/tmp/antisway_can_config_XXXXXX";
  const int fd = mkstemp(name);
  EXPECT_GE(fd, 0);
  close(fd);
  std::ofstream(name) << text;
  return name;
}

// Reads only the CAN sections, and root.finish(): a stray top-level key is an error too.
std::vector<ConfigIssue> load_file(const std::string& path, CanConfig& out) {
  IssueLog log(path);
  YAML::Node doc = parse_file(log);
  Section root(log, doc, "");
  if (log.empty()) {
    read_can_config(root, out);
    // A daemon file may also hold the controller's sections: they are not unknown keys.
    antisway::config::ControllerConfig controller;
    antisway::config::read_controller_config(root, controller);
    root.finish();
  }
  return log.issues();
}

std::vector<ConfigIssue> load(const std::string& text, CanConfig& out) {
  const std::string path = write_temp(text);
  auto issues = load_file(path, out);
  std::remove(path.c_str());
  return issues;
}

std::string all(const std::vector<ConfigIssue>& issues) {
  std::string s;
  for (const auto& i : issues) s += i.to_string() + "\n";
  return s;
}

// The one issue about `key`; fails the test when there is not exactly one.
ConfigIssue only_issue(const std::vector<ConfigIssue>& issues, const std::string& key) {
  int n = 0;
  ConfigIssue found;
  for (const auto& i : issues) {
    if (i.key == key) {
      ++n;
      found = i;
    }
  }
  EXPECT_EQ(n, 1) << "issues about " << key << ":\n" << all(issues);
  return found;
}

std::string source(const std::string& rel) { return std::string(ANTISWAY_SOURCE_DIR) + "/" + rel; }

// ---------------------------------------------------------------------------- files

TEST(CanConfig, TemplateLoadsWithTheDesignDefaults) {
  CanConfig c;
  const auto issues = load_file(source("config/commissioning.yaml"), c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  EXPECT_EQ(c.interface, "can0");
  EXPECT_DOUBLE_EQ(c.bitrate_bps, 1e6);
  EXPECT_DOUBLE_EQ(c.sync_period_s, 0.001);
  EXPECT_EQ(c.master_node_id, 127);
  EXPECT_EQ(c.drive.node.node_id, 1);
  EXPECT_EQ(c.inclinometer.node.node_id, 2);
  EXPECT_EQ(c.buttons.node.node_id, 3);
  ASSERT_TRUE(c.drive.node.identity.has_value());
  EXPECT_FALSE(c.drive.node.identity->revision.has_value());  // commented out in the template
  // CiA 301's predefined connection set (the README's COB-ID table).
  EXPECT_EQ(c.drive.tpdo1_cob_id, 0x181u);
  EXPECT_EQ(c.drive.tpdo2_cob_id, 0x281u);
  EXPECT_EQ(c.drive.rpdo1_cob_id, 0x201u);
  EXPECT_EQ(c.inclinometer.tpdo1_cob_id, 0x182u);
  EXPECT_EQ(c.buttons.tpdo1_cob_id, 0x183u);
  EXPECT_EQ(c.drive.mode, drivers::cia402::Mode::kCyclicSynchronousTorque);
  EXPECT_TRUE(c.drive.rated_torque_from_device);
  EXPECT_EQ(c.drive.rpdo1_deadline_ms, 50);  // given: a drive without 0x1400:05 fails
  EXPECT_TRUE(c.drive.rpdo1_deadline_given);
  EXPECT_FALSE(c.drive.max_torque_permille.has_value());  // commented out
  EXPECT_FALSE(c.inclinometer.resolution_mdeg.has_value());
  EXPECT_DOUBLE_EQ(c.drive.scaling.counts_per_motor_revolution, 4096.0);
  EXPECT_DOUBLE_EQ(c.drive.scaling.counts_per_metre, 0.0);
  EXPECT_NEAR(c.inclinometer.max_abs_angle_rad, 0.5, 1e-3);
  EXPECT_EQ(c.buttons.source, ButtonSource::kCan);
  EXPECT_EQ(c.buttons.gpio.chip, "gpiochip0");
  EXPECT_EQ(c.buttons.gpio.debounce_samples, 5u);
}

TEST(CanConfig, CraneSimFileHasCraneSimsIdentities) {
  CanConfig c;
  const auto issues = load_file(source("config/sim/daemon-sim.yaml"), c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  EXPECT_EQ(c.interface, "vcan0");
  ASSERT_TRUE(c.drive.node.identity.has_value());
  EXPECT_EQ(c.drive.node.identity->vendor_id, 0x00000A5Au);
  EXPECT_EQ(c.drive.node.identity->product_code, 0x402u);
  EXPECT_EQ(c.drive.node.identity->revision, 0x00010000u);
  EXPECT_EQ(c.inclinometer.node.identity->product_code, 0x410u);
  EXPECT_EQ(c.buttons.node.identity->product_code, 0x401u);
}

TEST(CanConfig, EmptyFileKeepsTheDefaults) {
  CanConfig c;
  const auto issues = load("{}\n", c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  EXPECT_EQ(c.drive.tpdo1_cob_id, 0x181u);
  EXPECT_EQ(c.drive.node.master_heartbeat_timeout_ms, 250);
}

// ---------------------------------------------------------------------------- bad files

TEST(CanConfig, UnknownKeyIsNamedWithLine) {
  CanConfig c;
  const auto issues = load("drive:\n  scaling:\n    gear_ratio: 5\n    gear_ration: 5\n", c);
  ASSERT_EQ(issues.size(), 1u) << all(issues);
  EXPECT_EQ(issues[0].line, 4);
  EXPECT_EQ(issues[0].key, "drive.scaling.gear_ration");
  EXPECT_NE(issues[0].message.find("unknown key"), std::string::npos);
}

TEST(CanConfig, WrongTypesAndValuesAreAllNamedAtOnce) {
  CanConfig c;
  const auto issues = load(
      "can:\n"
      "  bitrate_bps: fast\n"  // line 2
      "  master_node_id: 0\n"  // line 3
      "  interface: a/b\n"     // line 4
      "drive:\n"
      "  node_id: 200\n"                                  // line 6
      "  mode: position\n"                                // line 7
      "  identity: {vendor_id: 0xZZ, product_code: 1}\n"  // line 8
      "  scaling: {rated_torque_mnm: lots}\n"             // line 9
      "inclinometer:\n"
      "  resolution_mdeg: 2.5\n"    // line 11
      "  max_abs_angle_deg: 120\n"  // line 12
      "buttons:\n"
      "  source: keyboard\n"        // line 14
      "  can: {forward_bit: 8}\n",  // line 15
      c);
  EXPECT_EQ(issues.size(), 11u) << all(issues);
  EXPECT_EQ(only_issue(issues, "can.bitrate_bps").line, 2);
  EXPECT_EQ(only_issue(issues, "can.master_node_id").line, 3);
  EXPECT_EQ(only_issue(issues, "can.interface").line, 4);
  EXPECT_EQ(only_issue(issues, "drive.node_id").line, 6);
  EXPECT_EQ(only_issue(issues, "drive.mode").line, 7);
  const ConfigIssue vendor = only_issue(issues, "drive.identity.vendor_id");
  EXPECT_EQ(vendor.line, 8);
  EXPECT_NE(vendor.message.find("0xZZ"), std::string::npos);
  EXPECT_EQ(only_issue(issues, "drive.scaling.rated_torque_mnm").line, 9);
  EXPECT_EQ(only_issue(issues, "inclinometer.resolution_mdeg").line, 11);
  EXPECT_EQ(only_issue(issues, "inclinometer.max_abs_angle_deg").line, 12);
  EXPECT_EQ(only_issue(issues, "buttons.source").line, 14);
  EXPECT_EQ(only_issue(issues, "buttons.can.forward_bit").line, 15);
}

TEST(CanConfig, IdentityNeedsVendorAndProduct) {
  CanConfig c;
  const auto issues = load("drive:\n  identity: {revision: 3}\n", c);
  EXPECT_EQ(issues.size(), 2u) << all(issues);
  only_issue(issues, "drive.identity.vendor_id");
  only_issue(issues, "drive.identity.product_code");
}

TEST(CanConfig, HexAndDecimalAreTheSameNumber) {
  CanConfig c;
  const auto issues = load(
      "drive:\n  identity: {vendor_id: 0x0000ABCD, product_code: 43981, revision: 0xFFFFFFFF}\n",
      c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  EXPECT_EQ(c.drive.node.identity->vendor_id, 43981u);
  EXPECT_EQ(c.drive.node.identity->product_code, 0xABCDu);
  EXPECT_EQ(c.drive.node.identity->revision, 4294967295u);
  EXPECT_EQ(load("drive:\n  identity: {vendor_id: 0x100000000, product_code: 1}\n", c).size(), 1u);
  EXPECT_EQ(load("drive:\n  identity: {vendor_id: -1, product_code: 1}\n", c).size(), 1u);
}

TEST(CanConfig, NodeIdsMustBeDistinctIncludingTheMaster) {
  CanConfig c;
  // The clash is reported where the file says it (line 2), naming the other node.
  auto issues = load("drive:\n  node_id: 2\n", c);
  const ConfigIssue clash = only_issue(issues, "drive.node_id");
  EXPECT_EQ(clash.line, 2);
  EXPECT_NE(clash.message.find("inclinometer.node_id"), std::string::npos) << clash.message;
  // The drive's TPDO1 followed the node id to 0x182, the inclinometer's: reported too.
  EXPECT_NE(only_issue(issues, "drive.tpdo1_cob_id").message.find("inclinometer.tpdo1_cob_id"),
            std::string::npos);
  EXPECT_EQ(issues.size(), 2u) << all(issues);

  c = CanConfig{};
  issues = load("can: {master_node_id: 3}\n", c);
  ASSERT_EQ(issues.size(), 1u) << all(issues);
  EXPECT_EQ(issues[0].key, "can.master_node_id");
  EXPECT_EQ(issues[0].line, 1);
  EXPECT_NE(issues[0].message.find("buttons.can.node_id"), std::string::npos);
  // With GPIO buttons the I/O module is not on the bus: node 3 is free for the master.
  c = CanConfig{};
  EXPECT_TRUE(load("can: {master_node_id: 3}\nbuttons: {source: gpio}\n", c).empty());
}

TEST(CanConfig, HeartbeatConsumerTimesMustExceedTheProducerPeriods) {
  CanConfig c;
  auto issues = load(
      "drive:\n"
      "  heartbeat_producer_ms: 100\n"
      "  heartbeat_timeout_ms: 100\n"         // line 3: not greater
      "  master_heartbeat_timeout_ms: 50\n",  // line 4: below can.master_heartbeat_ms = 100
      c);
  ASSERT_EQ(issues.size(), 2u) << all(issues);
  EXPECT_EQ(only_issue(issues, "drive.heartbeat_timeout_ms").line, 3);
  EXPECT_EQ(only_issue(issues, "drive.master_heartbeat_timeout_ms").line, 4);

  c = CanConfig{};
  issues = load("can: {master_heartbeat_ms: 0}\n", c);  // the drive would time out at once
  ASSERT_EQ(issues.size(), 1u) << all(issues);
  EXPECT_EQ(issues[0].key, "drive.master_heartbeat_timeout_ms");
}

TEST(CanConfig, ScalingGivenOneWayOnly) {
  CanConfig c;
  auto issues = load(
      "drive:\n  scaling:\n    counts_per_metre: 100000\n    counts_per_motor_revolution: 4096\n",
      c);
  ASSERT_EQ(issues.size(), 1u) << all(issues);
  EXPECT_EQ(issues[0].key, "drive.scaling.counts_per_metre");
  EXPECT_EQ(issues[0].line, 3);

  c = CanConfig{};
  issues = load("drive:\n  scaling: {counts_per_metre: 100000, rated_torque_mnm: 2000}\n", c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  EXPECT_DOUBLE_EQ(c.drive.scaling.counts_per_metre, 100000.0);
  EXPECT_DOUBLE_EQ(c.drive.scaling.counts_per_motor_revolution, 0.0);
  EXPECT_FALSE(c.drive.rated_torque_from_device);
  EXPECT_DOUBLE_EQ(c.drive.scaling.rated_torque_mnm, 2000.0);
}

TEST(CanConfig, ButtonInputsMustBeDistinct) {
  CanConfig c;
  auto issues = load(
      "buttons:\n  can: {forward_bit: 2, backward_bit: 2}\n"
      "  gpio: {chip: gpiochip1, forward_line: 17, backward_line: 17}\n",
      c);
  ASSERT_EQ(issues.size(), 2u) << all(issues);
  EXPECT_EQ(only_issue(issues, "buttons.can.backward_bit").line, 2);
  const ConfigIssue gpio = only_issue(issues, "buttons.gpio.backward_line");
  EXPECT_EQ(gpio.line, 3);
  EXPECT_NE(gpio.message.find("17"), std::string::npos);
}

TEST(CanConfig, PdoCobIdsAreCheckedAgainstCia301AndEachOther) {
  CanConfig c;
  auto issues = load(
      "drive:\n"
      "  tpdo1_cob_id: 0x601\n"   // line 2: SDO request range, restricted
      "  tpdo2_cob_id: 0x182\n"   // line 3: the inclinometer's default
      "  rpdo1_cob_id: 0x800\n",  // line 4: not 11 bits
      c);
  ASSERT_EQ(issues.size(), 3u) << all(issues);
  EXPECT_EQ(only_issue(issues, "drive.tpdo1_cob_id").line, 2);
  EXPECT_EQ(only_issue(issues, "drive.rpdo1_cob_id").line, 4);
  // Reported where the file gives it (line 3), naming the inclinometer's default 0x182.
  const ConfigIssue dup = only_issue(issues, "drive.tpdo2_cob_id");
  EXPECT_EQ(dup.line, 3);
  EXPECT_NE(dup.message.find("inclinometer.tpdo1_cob_id"), std::string::npos);

  c = CanConfig{};
  issues = load("drive:\n  tpdo1_cob_id: 0x82\n", c);  // EMCY of node 2
  ASSERT_EQ(issues.size(), 1u) << all(issues);
  EXPECT_NE(issues[0].message.find("EMCY"), std::string::npos);
}

TEST(CanConfig, RestrictedIdsOfCia301) {
  // CiA 301 Table 2: 000h, 001h-07Fh, 101h-180h, 581h-5FFh, 601h-67Fh, 6E0h-6FFh, 701h-77Fh,
  // 780h-7FFh.
  for (std::uint32_t id : {0x000u, 0x07Fu, 0x101u, 0x180u, 0x581u, 0x5FFu, 0x601u, 0x67Fu, 0x6E0u,
                           0x6FFu, 0x701u, 0x77Fu, 0x780u, 0x7FFu}) {
    EXPECT_TRUE(is_restricted_can_id(id)) << std::hex << id;
  }
  for (std::uint32_t id :
       {0x080u, 0x100u, 0x181u, 0x1FFu, 0x580u, 0x600u, 0x680u, 0x6DFu, 0x700u}) {
    EXPECT_FALSE(is_restricted_can_id(id)) << std::hex << id;
  }
}

TEST(CanConfig, CobIdsFollowAChangedNodeIdUnlessGiven) {
  CanConfig c;
  const auto issues = load("drive: {node_id: 5, rpdo1_cob_id: 0x301}\n", c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  EXPECT_EQ(c.drive.tpdo1_cob_id, 0x185u);
  EXPECT_EQ(c.drive.tpdo2_cob_id, 0x285u);
  EXPECT_EQ(c.drive.rpdo1_cob_id, 0x301u);
}

TEST(CanConfig, StaleTimesMustExceedTheSyncPeriod) {
  CanConfig c;
  const auto issues = load("can: {sync_period_s: 0.05}\n", c);  // 20 ms staleness < 50 ms
  ASSERT_EQ(issues.size(), 1u) << all(issues);
  EXPECT_EQ(issues[0].key, "inclinometer.stale_after_s");
}

TEST(CanConfig, OverloadedBusIsAnError) {
  CanConfig c;
  // 520 bits per cycle (see BusLoad below) at 125 kbit/s take 4.2 ms: a 1 ms cycle cannot fit.
  const auto issues = load("can:\n  bitrate_bps: 125000\n", c);
  ASSERT_EQ(issues.size(), 1u) << all(issues);
  EXPECT_EQ(issues[0].key, "can.bitrate_bps");
  EXPECT_EQ(issues[0].line, 2);
}

// ---------------------------------------------------------------------------- hoist

TEST(CanConfig, WithoutAHoistSectionThereIsNoHoist) {
  CanConfig c;
  const auto issues = load("drive: {node_id: 1}\n", c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  EXPECT_FALSE(c.hoist.has_value());
}

TEST(CanConfig, HoistSectionWithItsDefaults) {
  CanConfig c;
  const auto issues = load(
      "hoist:\n  drum: {increments_per_motor_revolution: 4096, gear_ratio: 20, drum_diameter_m: "
      "0.2, reeving: 2, rated_torque_mnm: 2000, rope_length_at_reference_m: 1.5, "
      "reference_position_increments: 1000}\n",
      c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  ASSERT_TRUE(c.hoist.has_value());
  EXPECT_EQ(c.hoist->node.node_id, 4);
  EXPECT_EQ(c.hoist->tpdo1_cob_id, 0x184u);  // DESIGN's pattern: 0x180 + node
  EXPECT_EQ(c.hoist->tpdo2_cob_id, 0x284u);
  EXPECT_EQ(c.hoist->rpdo1_cob_id, 0x204u);
  EXPECT_EQ(c.hoist->drum.reeving, 2);
  EXPECT_EQ(c.hoist->drum.reference_position_increments, 1000);
  EXPECT_EQ(c.hoist->up_bit, 2u);
  EXPECT_EQ(c.hoist->down_bit, 3u);
  // A changed node id moves the predefined COB-IDs with it.
  CanConfig moved;
  ASSERT_TRUE(load("hoist: {node_id: 6}\n", moved).empty());
  EXPECT_EQ(moved.hoist->tpdo1_cob_id, 0x186u);
  EXPECT_EQ(moved.hoist->rpdo1_cob_id, 0x206u);
}

TEST(CanConfig, HoistMistakesAreNamedAtTheirKey) {
  const struct {
    const char* yaml;
    const char* key;
  } rows[] = {
      {"hoist: {node_id: 1}\n", "hoist.node_id"},  // the travel drive's
      {"hoist: {tpdo1_cob_id: 0x181}\n", "hoist.tpdo1_cob_id"},
      {"hoist: {rope_length_min_m: 5, rope_length_max_m: 4}\n", "hoist.rope_length_max_m"},
      {"hoist: {up_bit: 3, down_bit: 3}\n", "hoist.down_bit"},
      {"hoist: {up_bit: 0}\n", "hoist.up_bit"},  // buttons.can.forward_bit
      {"hoist: {drum: {reeving: 0}}\n", "hoist.drum.reeving"},
      {"hoist: {drum: {increments_per_metre: 1000, increments_per_motor_revolution: 4096}}\n",
       "hoist.drum.increments_per_metre"},
      {"hoist: {speed_max_mps: 0}\n", "hoist.speed_max_mps"},
      {"hoist: {lenght_max_m: 4}\n", "hoist.lenght_max_m"},
  };
  for (const auto& row : rows) {
    CanConfig c;
    const auto issues = load(row.yaml, c);
    ASSERT_FALSE(issues.empty()) << row.yaml;
    bool named = false;
    for (const ConfigIssue& i : issues) named |= i.key == row.key;
    EXPECT_TRUE(named) << row.yaml << " gave: " << all(issues);
  }
}

// With GPIO buttons and a hoist the hoist's up and down buttons are two more lines of the chip
// (buttons.gpio.hoist_up_line, hoist_down_line; 2 and 3 by default), all four distinct; without a
// hoist they are not requested. A clash is named at the hoist's line key.
TEST(CanConfig, GpioHoistLinesWithAHoistAndDistinctFromTheTravels) {
  CanConfig c;
  const std::string gpio =
      "buttons: {source: gpio, gpio: {chip: gpiochip1, forward_line: 4, backward_line: 5, "
      "hoist_up_line: 6, hoist_down_line: 7}}\n";
  ASSERT_TRUE(load(gpio + "hoist: {}\n", c).empty()) << all(load(gpio + "hoist: {}\n", c));
  const auto g = gpio_inputs_config(c);
  EXPECT_TRUE(g.hoist_buttons);
  EXPECT_EQ(g.hoist_up_line, 6u);
  EXPECT_EQ(g.hoist_down_line, 7u);
  CanConfig no_hoist;
  ASSERT_TRUE(load(gpio, no_hoist).empty());
  EXPECT_FALSE(gpio_inputs_config(no_hoist).hoist_buttons);
  CanConfig defaults;
  ASSERT_TRUE(load("buttons: {source: gpio}\nhoist: {}\n", defaults).empty());
  EXPECT_EQ(gpio_inputs_config(defaults).hoist_up_line, 2u);
  EXPECT_EQ(gpio_inputs_config(defaults).hoist_down_line, 3u);
  const struct {
    const char* yaml;
    const char* key;
  } rows[] = {
      {"buttons: {source: gpio, gpio: {hoist_up_line: 0}}\nhoist: {}\n",
       "buttons.gpio.hoist_up_line"},  // forward_line
      {"buttons: {source: gpio, gpio: {hoist_down_line: 2}}\nhoist: {}\n",
       "buttons.gpio.hoist_down_line"},  // hoist_up_line
  };
  for (const auto& row : rows) {
    CanConfig bad;
    const auto issues = load(row.yaml, bad);
    bool named = false;
    for (const ConfigIssue& i : issues) named |= i.key == row.key;
    EXPECT_TRUE(named) << row.yaml << " gave: " << all(issues);
  }
  CanConfig clash_without_hoist;  // the hoist's lines are not requested: no clash
  EXPECT_TRUE(
      load("buttons: {source: gpio, gpio: {hoist_up_line: 0}}\n", clash_without_hoist).empty());
}

// ---------------------------------------------------------------------------- plans

void expect_pdo(const PdoCommissioning& p, PdoDirection dir, unsigned number, std::uint32_t cob_id,
                const std::vector<std::uint32_t>& mapping) {
  EXPECT_EQ(p.direction, dir);
  EXPECT_EQ(p.number, number);
  EXPECT_EQ(p.cob_id, cob_id);
  EXPECT_TRUE(p.enabled);
  EXPECT_EQ(p.transmission_type, 1);  // synchronous, every SYNC
  std::vector<std::uint32_t> got;
  for (const auto& e : p.entries) got.push_back(e.mapping_value());
  EXPECT_EQ(got, mapping);
}

TEST(CanPlans, HoistPlanIsAVelocityDriveWithItsThreePdos) {
  CanConfig c;
  c.hoist.emplace();
  const NodeCommissioning p = hoist_commissioning(c);
  EXPECT_EQ(p.node, 4);
  ASSERT_EQ(p.pdos.size(), 3u);
  // CiA 402 mapping values (index << 16 | sub << 8 | bits): 0x6041 u16, 0x606C i32; 0x6064 i32,
  // 0x6077 i16; 0x6040 u16, 0x60FF i32.
  expect_pdo(p.pdos[0], PdoDirection::kTpdo, 1, 0x184, {0x60410010, 0x606C0020});
  expect_pdo(p.pdos[1], PdoDirection::kTpdo, 2, 0x284, {0x60640020, 0x60770010});
  expect_pdo(p.pdos[2], PdoDirection::kRpdo, 1, 0x204, {0x60400010, 0x60FF0020});
  ASSERT_TRUE(p.mode_of_operation.has_value());
  EXPECT_EQ(*p.mode_of_operation, 9);  // cyclic synchronous velocity
  bool cycle = false;
  for (const auto& w : p.writes) cycle |= w.index == 0x1006 && w.value == 1000;
  EXPECT_TRUE(cycle) << "0x1006 = 1000 us";
  EXPECT_THROW(hoist_commissioning(CanConfig{}), std::invalid_argument);
}

TEST(CanPlans, DrivePlanInTorqueMode) {
  CanConfig c;
  c.drive.node.identity = drivers::IdentityCheck{0x1234, 0x5678, std::nullopt};
  const NodeCommissioning p = drive_commissioning(c);
  EXPECT_TRUE(drivers::check_plan(p).empty());
  EXPECT_EQ(p.node, 1);
  ASSERT_TRUE(p.identity.has_value());
  EXPECT_EQ(p.identity->vendor_id, 0x1234u);
  ASSERT_EQ(p.reads.size(), 1u);
  EXPECT_EQ(p.reads[0].index, 0x6076);  // motor rated torque, UNSIGNED32
  EXPECT_EQ(p.reads[0].size, 4);
  ASSERT_EQ(p.pdos.size(), 3u);
  // CiA 402 objects as mapping values 0xIIIISSLL.
  expect_pdo(p.pdos[0], PdoDirection::kTpdo, 1, 0x181, {0x60410010, 0x606C0020});
  expect_pdo(p.pdos[1], PdoDirection::kTpdo, 2, 0x281, {0x60640020, 0x60770010});
  expect_pdo(p.pdos[2], PdoDirection::kRpdo, 1, 0x201, {0x60400010, 0x60710010});
  EXPECT_EQ(p.heartbeat_producer_ms, 100);
  ASSERT_EQ(p.heartbeat_consumers.size(), 1u);
  const auto& hb = p.heartbeat_consumers[0];
  // 0x1016:01 = (master node id << 16) | time in ms = 0x007F00FA.
  EXPECT_EQ((std::uint32_t{hb.producer} << 16) | hb.time_ms, 0x007F00FAu);
  EXPECT_EQ(p.mode_of_operation, 10);
  EXPECT_TRUE(p.mode_change.clear_halt_before_mode_change);
  EXPECT_TRUE(p.start);
}

TEST(CanPlans, DrivePlanInVelocityModeWithGivenTorque) {
  CanConfig c;
  const auto issues = load(
      "drive:\n  mode: velocity\n  clear_halt_before_mode_change: false\n"
      "  scaling: {rated_torque_mnm: 5000}\n",
      c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  const NodeCommissioning p = drive_commissioning(c);
  EXPECT_TRUE(p.reads.empty());
  EXPECT_FALSE(p.identity.has_value());
  ASSERT_EQ(p.pdos.size(), 3u);
  expect_pdo(p.pdos[2], PdoDirection::kRpdo, 1, 0x201, {0x60400010, 0x60FF0020, 0x60B20010});
  EXPECT_EQ(p.mode_of_operation, 9);
  EXPECT_FALSE(p.mode_change.clear_halt_before_mode_change);
}

TEST(CanPlans, DrivePlanWritesTheSyncPeriodAsCommunicationCyclePeriod) {
  CanConfig c;
  ASSERT_TRUE(load("can:\n  sync_period_s: 0.005\n", c).empty());
  const NodeCommissioning p = drive_commissioning(c);
  // CiA 301 0x1006:00, UNSIGNED32 in microseconds: 5 ms = 5000 = 0x1388.
  ASSERT_EQ(p.writes.size(), 1u);
  EXPECT_EQ(p.writes[0].index, 0x1006);
  EXPECT_EQ(p.writes[0].subindex, 0);
  EXPECT_EQ(p.writes[0].size, 4);
  EXPECT_EQ(p.writes[0].value, 5000u);
  CanConfig off;
  ASSERT_TRUE(load("drive:\n  write_cycle_period: false\n", off).empty());
  EXPECT_TRUE(drive_commissioning(off).writes.empty());
}

// Issue 12: the drive-side protection and the drive's own limits, as SDO writes by hand from
// CiA 301 / 402: 0x1400:05 (RPDO1 event timer = deadline, UNSIGNED16 ms), 0x607F (UNSIGNED32,
// velocity units: 4096 * 10 / (2 pi 0.05) = 130379.72 increments per metre), 0x6080
// (UNSIGNED32 rpm: 1 m/s = 10 * 60 / (2 pi 0.05) = 1909.86 rpm), 0x6072 (UNSIGNED16 per mille).
TEST(CanPlans, DriveSafetyKeysAreWrittenAndReadBack) {
  CanConfig c;
  const auto issues = load(
      "drive:\n  rpdo1_deadline_ms: 50\n  max_profile_velocity_mps: 1.5\n"
      "  max_motor_speed_mps: 2.0\n  max_torque_permille: 800\n",
      c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  const NodeCommissioning p = drive_commissioning(c);
  ASSERT_EQ(p.writes.size(), 5u);  // 0x1006 first
  struct Want {
    std::uint16_t index;
    std::uint8_t sub;
    std::uint32_t value;
    std::uint8_t size;
  };
  const Want want[] = {{0x1400, 5, 50, 2},
                       {0x607F, 0, 195570, 4},  // 1.5 * 130379.72 = 195569.6
                       {0x6080, 0, 3820, 4},    // 2.0 * 1909.86 = 3819.7
                       {0x6072, 0, 800, 2}};
  for (std::size_t i = 0; i < 4; ++i) {
    const drivers::SdoValueWrite& w = p.writes[i + 1];
    EXPECT_EQ(w.index, want[i].index) << i;
    EXPECT_EQ(w.subindex, want[i].sub) << i;
    EXPECT_EQ(w.value, want[i].value) << i;
    EXPECT_EQ(w.size, want[i].size) << i;
    EXPECT_FALSE(w.optional) << i;  // given in the file: a drive without it fails
    EXPECT_TRUE(w.read_back) << i;
  }
  EXPECT_NE(p.writes[1].what.find("drive.rpdo1_deadline_ms"), std::string::npos);
}

TEST(CanPlans, DerivedSpeedLimitsAreOnlyTried) {
  CanConfig c;
  derive_drive_speed_limits(c.drive, 1.2);  // limits.cart_velocity_max_mps of the template
  const NodeCommissioning p = drive_commissioning(c);
  ASSERT_EQ(p.writes.size(), 3u);
  // 1.2 * 1.2 = 1.44 m/s: 187746.8 increments/s and 2750.2 rpm.
  EXPECT_EQ(p.writes[1].index, 0x607F);
  EXPECT_EQ(p.writes[1].value, 187747u);
  EXPECT_TRUE(p.writes[1].optional);
  EXPECT_EQ(p.writes[2].index, 0x6080);
  EXPECT_EQ(p.writes[2].value, 2750u);
  EXPECT_TRUE(p.writes[2].optional);
  // A limit given in the file is kept, and stays required.
  CanConfig given;
  ASSERT_TRUE(load("drive:\n  max_motor_speed_mps: 3.0\n", given).empty());
  derive_drive_speed_limits(given.drive, 1.2);
  EXPECT_DOUBLE_EQ(*given.drive.max_motor_speed_mps, 3.0);
  EXPECT_DOUBLE_EQ(*given.drive.max_profile_velocity_mps, 1.44);
  EXPECT_TRUE(given.drive.max_motor_speed_given);
  // Without derivation (a configuration built in code) nothing is written.
  EXPECT_EQ(drive_commissioning(CanConfig{}).writes.size(), 1u);
}

TEST(CanConfig, DriveSafetyKeysAreRangeChecked) {
  CanConfig c;
  const auto issues = load(
      "drive:\n  rpdo1_deadline_ms: 2\n  max_profile_velocity_mps: -1.0\n"
      "  max_motor_speed_mps: 0.0\n  max_torque_permille: 0\n",
      c);
  EXPECT_NE(only_issue(issues, "drive.rpdo1_deadline_ms").message.find("two SYNC periods"),
            std::string::npos)
      << all(issues);
  EXPECT_NE(only_issue(issues, "drive.max_profile_velocity_mps").message.find("out of range"),
            std::string::npos)
      << all(issues);
  only_issue(issues, "drive.max_motor_speed_mps");
  EXPECT_NE(only_issue(issues, "drive.max_torque_permille").message.find("no torque"),
            std::string::npos)
      << all(issues);
  CanConfig big;
  const auto too_long = load("drive:\n  rpdo1_deadline_ms: 65536\n", big);
  EXPECT_EQ(only_issue(too_long, "drive.rpdo1_deadline_ms").line, 2) << all(too_long);
  CanConfig ok;
  EXPECT_TRUE(load("can:\n  sync_period_s: 0.002\ndrive:\n  rpdo1_deadline_ms: 5\n", ok).empty());
}

TEST(CanConfig, TorqueModeWithoutDriveSideProtectionWarns) {
  CanConfig c;  // torque mode, master heartbeat consumer 250 ms, no deadline
  std::vector<std::string> w = can_config_warnings(c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("drive.rpdo1_deadline_ms"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("250 ms"), std::string::npos) << w[0];
  c.drive.node.master_heartbeat_timeout_ms = 0;
  w = can_config_warnings(c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("neither"), std::string::npos) << w[0];
  c.drive.rpdo1_deadline_ms = 50;
  w = can_config_warnings(c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("drive.master_heartbeat_timeout_ms"), std::string::npos) << w[0];
  c.drive.node.master_heartbeat_timeout_ms = 250;
  EXPECT_TRUE(can_config_warnings(c).empty());
  CanConfig velocity;
  velocity.drive.mode = drivers::cia402::Mode::kCyclicSynchronousVelocity;
  velocity.drive.node.master_heartbeat_timeout_ms = 0;
  EXPECT_TRUE(can_config_warnings(velocity).empty());  // the drive's own loop holds a speed
}

TEST(CanPlans, InclinometerAndIoModulePlans) {
  CanConfig c;
  const std::vector<NodeCommissioning> plans = commissioning_plans(c);
  ASSERT_EQ(plans.size(), 3u);
  const NodeCommissioning& incl = plans[1];
  EXPECT_EQ(incl.node, 2);
  ASSERT_EQ(incl.reads.size(), 1u);
  EXPECT_EQ(incl.reads[0].index, 0x6000);  // resolution, UNSIGNED16
  EXPECT_EQ(incl.reads[0].size, 2);
  ASSERT_EQ(incl.pdos.size(), 1u);
  expect_pdo(incl.pdos[0], PdoDirection::kTpdo, 1, 0x182, {0x60100010});
  EXPECT_TRUE(incl.heartbeat_consumers.empty());
  EXPECT_FALSE(incl.mode_of_operation.has_value());
  const NodeCommissioning& io = plans[2];
  EXPECT_EQ(io.node, 3);
  ASSERT_EQ(io.pdos.size(), 1u);
  expect_pdo(io.pdos[0], PdoDirection::kTpdo, 1, 0x183, {0x60000108});

  c.buttons.source = ButtonSource::kGpio;
  EXPECT_EQ(commissioning_plans(c).size(), 2u);
}

// With a hoist section the start-up commissions the hoist drive last (mode 9) and watches its
// heartbeat (node 4, 250 ms); without one nothing of it is planned.
TEST(CanPlans, TheHoistIsCommissionedLastAndWatched) {
  CanConfig c;
  c.hoist = HoistCanConfig{};
  const std::vector<NodeCommissioning> plans = commissioning_plans(c);
  ASSERT_EQ(plans.size(), 4u);
  EXPECT_EQ(plans[3].node, 4);
  ASSERT_TRUE(plans[3].mode_of_operation.has_value());
  EXPECT_EQ(static_cast<int>(*plans[3].mode_of_operation), 9);
  const auto w = heartbeat_watches(c);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[3].node, 4);
  EXPECT_EQ(w[3].timeout_ns, 250'000'000u);
  c.hoist.reset();
  EXPECT_EQ(commissioning_plans(c).size(), 3u);
  EXPECT_EQ(heartbeat_watches(c).size(), 3u);
}

TEST(CanPlans, HeartbeatWatchListAndSdoTimeout) {
  CanConfig c;
  c.inclinometer.node.heartbeat_timeout_ms = 0;
  const auto w = heartbeat_watches(c);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].node, 1);
  EXPECT_EQ(w[0].timeout_ns, 250'000'000u);
  EXPECT_EQ(w[1].node, 3);
  EXPECT_EQ(commissioning_options(c).sdo_response_timeout, std::chrono::milliseconds(200));
}

TEST(CanPlans, DeviceValuesComeFromTheReport) {
  CanConfig c;
  EXPECT_THROW(drive_config(c), std::invalid_argument);  // 0x6076 not read yet
  drivers::CommissioningReport drive_report;
  drive_report.values_read = {{0x6076, 0, 5000}};
  const drivers::Cia402DriveConfig d = drive_config(c, &drive_report);
  const drivers::DriveScaling s(d.scaling);
  // 4096 counts/rev * 10 / (2 pi 0.05 m) and 5 Nm / 1000 * 10 / 0.05 m = 1 N per mille.
  EXPECT_NEAR(s.counts_per_metre(), 4096.0 * 10.0 / (2.0 * std::numbers::pi * 0.05), 1e-9);
  EXPECT_NEAR(s.newton_per_per_mille(), 1.0, 1e-12);

  drivers::CommissioningReport incl_report;
  incl_report.values_read = {{0x6000, 0, 10}};
  EXPECT_EQ(inclinometer_config(c, &incl_report).resolution_millideg, 10);
  try {
    inclinometer_config(c);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0x6000"), std::string::npos) << e.what();
  }
  c.inclinometer.resolution_mdeg = 100;
  EXPECT_EQ(inclinometer_config(c).resolution_millideg, 100);
}

TEST(CanPlans, InputConfigs) {
  CanConfig c;
  const auto issues = load(
      "inclinometer: {mounting_offset_deg: 1.5, invert_sign: true, stale_after_s: 0.05}\n"
      "buttons:\n  can: {forward_bit: 4, backward_bit: 5, active_low: true, debounce_samples: 2}\n"
      "  gpio: {chip: gpiochip2, forward_line: 7, backward_line: 9}\n",
      c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  c.inclinometer.resolution_mdeg = 10;
  const auto incl = inclinometer_config(c);
  EXPECT_NEAR(incl.mounting_offset_rad, 1.5 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_TRUE(incl.invert_sign);
  EXPECT_EQ(incl.stale_after_ns, 50'000'000u);
  EXPECT_EQ(incl.sync_period_ns, 1'000'000u);  // can.sync_period_s, default 1 ms
  const auto can = cia401_inputs_config(c);
  EXPECT_EQ(can.node, 3);
  EXPECT_EQ(can.tpdo1_cob_id, 0x183u);
  EXPECT_EQ(can.forward_bit, 4u);
  EXPECT_EQ(can.backward_bit, 5u);
  EXPECT_TRUE(can.active_low);
  EXPECT_EQ(can.debounce_samples, 2u);
  EXPECT_EQ(can.stale_after_ns, 100'000'000u);
  EXPECT_EQ(can.sync_period_ns, 1'000'000u);
  const auto gpio = gpio_inputs_config(c);
  EXPECT_EQ(gpio.chip, "gpiochip2");
  EXPECT_EQ(gpio.forward_line, 7u);
  EXPECT_EQ(gpio.backward_line, 9u);
}

// ---------------------------------------------------------------------------- bus load

TEST(BusLoad, FrameLengthsCountedByHand) {
  // 8 bytes: 1 SOF + 11 id + 1 RTR + 1 IDE + 1 r0 + 4 DLC + 64 data + 15 CRC = 98 stuffable bits,
  // worst case a stuff bit after the first 5 and then every 4: floor((98 - 1) / 4) = 24; then
  // 1 CRC delimiter + 2 ACK + 7 EOF + 3 intermission = 13: 98 + 24 + 13 = 135.
  EXPECT_EQ(can_frame_bits_worst_case(8), 135u);
  // 0 bytes (SYNC): 34 stuffable, floor(33 / 4) = 8 stuff bits, 13 more: 55.
  EXPECT_EQ(can_frame_bits_worst_case(0), 55u);
  // By hand: five 8-byte frames per ms at 1 Mbit/s load the bus by roughly two thirds.
  EXPECT_NEAR(5 * 135 / 1000.0, 2.0 / 3.0, 0.01);
}

TEST(BusLoad, DefaultConfigurationAgainstAHandCount) {
  const CanConfig c;
  // Per 1 ms cycle, worst-case bits 47 + 8n + floor((33 + 8n) / 4):
  //   SYNC, 0 bytes:                              47 +  0 +  8 =  55
  //   drive RPDO1, controlword + torque, 4 bytes: 47 + 32 + 16 =  95
  //   drive TPDO1, statusword + velocity, 6:      47 + 48 + 20 = 115
  //   drive TPDO2, position + torque, 6:                         115
  //   inclinometer TPDO1, slope, 2:               47 + 16 + 12 =  75
  //   I/O TPDO1, inputs, 1:                       47 +  8 + 10 =  65
  //   => 520 bits per ms = 520 000 bit/s.
  // Heartbeats, 1 byte (65 bits), every 100 ms: master, drive, inclinometer, I/O = 4 * 650 bit/s.
  const double expected = (520'000.0 + 4 * 650.0) / 1'000'000.0;  // 0.5226
  EXPECT_NEAR(bus_load(c, 0.001), expected, 1e-12);
  const BusLoadEstimate e = estimate_bus_load(c, 0.001);
  EXPECT_EQ(e.frames.size(), 10u);
  EXPECT_NEAR(e.bits_per_s, 522'600.0, 1e-6);

  // Velocity mode: RPDO1 is 8 bytes (controlword, target velocity, torque offset): 135 bits,
  // 40 more per cycle. GPIO buttons: no I/O TPDO and no I/O heartbeat.
  CanConfig v;
  v.drive.mode = drivers::cia402::Mode::kCyclicSynchronousVelocity;
  v.buttons.source = ButtonSource::kGpio;
  EXPECT_NEAR(bus_load(v, 0.001), (520'000.0 + 40'000.0 - 65'000.0 + 3 * 650.0) / 1e6, 1e-12);
  // At 500 kbit/s the same default cycle takes twice the share.
  CanConfig slow;
  slow.bitrate_bps = 500'000.0;
  EXPECT_NEAR(bus_load(slow, 0.001), 2 * expected, 1e-12);
  EXPECT_THROW(bus_load(c, 0.0), std::invalid_argument);

  // A hoist adds RPDO1 (controlword + target velocity, 6 bytes: 115 bits), TPDO1 and TPDO2
  // (115 each) per cycle and its heartbeat (65 bits every 100 ms).
  CanConfig h;
  h.hoist.emplace();
  EXPECT_NEAR(bus_load(h, 0.001), (520'000.0 + 3 * 115'000.0 + 5 * 650.0) / 1e6, 1e-12);
  EXPECT_EQ(estimate_bus_load(h, 0.001).frames.size(), 14u);
}

// ---------------------------------------------------------------------------- crane-sim

TEST(CanPlans, CraneSimFileCommissionsCraneSim) {
  CanConfig c;
  const auto issues = load_file(source("config/sim/daemon-sim.yaml"), c);
  ASSERT_TRUE(issues.empty()) << all(issues);
  c.drive.mode = drivers::cia402::Mode::kCyclicSynchronousVelocity;  // so that 0x6060 is written

  drivers::InprocBus bus;
  auto master = bus.attach("master", 1 << 16);
  auto sim_ep = bus.attach("crane-sim", 1 << 16);
  crane_sim::CraneSim sim(*sim_ep, crane_sim::paper_sim_scenario(), crane_sim::Stepping::kLockstep);
  const std::uint64_t now_ns = 1'000'000;
  sim.power_on(now_ns);
  drivers::CommissioningOptions options = commissioning_options(c);
  options.sdo.idle = [&] { sim.poll(now_ns); };

  std::vector<drivers::CommissioningReport> reports;
  for (const NodeCommissioning& plan : commissioning_plans(c)) {
    reports.push_back(drivers::commission_node(*master, plan, options));
    ASSERT_TRUE(reports.back().ok) << reports.back().error;
  }
  sim.poll(now_ns);  // the last NMT start
  EXPECT_EQ(reports[0].vendor_id, 0x00000A5Au);
  EXPECT_EQ(reports[0].mode_displayed, 9);
  // What crane-sim's dictionaries now hold.
  auto& drive_od = sim.drive().od();
  EXPECT_EQ(drive_od.at(0x1016, 1).value, (127 << 16) | 250);
  EXPECT_EQ(drive_od.at(0x1017, 0).value, 100);
  EXPECT_EQ(drive_od.at(0x6060, 0).value, 9);
  EXPECT_EQ(drive_od.at(0x1600, 0).value, 3);  // RPDO1: controlword, velocity, torque offset
  EXPECT_EQ(drive_od.at(0x1600, 2).value, 0x60FF0020);
  EXPECT_EQ(sim.drive().nmt_state(), drivers::canopen::NmtState::kOperational);
  EXPECT_EQ(sim.inclinometer().nmt_state(), drivers::canopen::NmtState::kOperational);
  EXPECT_EQ(sim.io().nmt_state(), drivers::canopen::NmtState::kOperational);

  // The drivers configured from the reports: crane-sim's 5000 mNm and 0.01 deg.
  const drivers::Cia402DriveConfig d = drive_config(c, &reports[0]);
  EXPECT_DOUBLE_EQ(d.scaling.rated_torque_mnm, 5000.0);
  EXPECT_NEAR(drivers::DriveScaling(d.scaling).counts_per_metre(),
              sim.drive().increments_per_metre(), 1e-9);
  EXPECT_EQ(inclinometer_config(c, &reports[1]).resolution_millideg, 10);
}

}  // namespace
}  // namespace antisway::config
