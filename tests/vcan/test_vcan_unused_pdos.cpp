// Issue 12 (a) on a real SocketCAN interface: crane-sim's drive comes up with extra default PDOs
// valid (--extra-default-pdos: RPDO2..4 each with the controlword, TPDO3..4 synchronous), as an
// independent CiA 402 drive did. candump records the bus while the master (drivers/ through
// tools/canopen_master) commissions crane-sim; afterwards every SYNC carries exactly the cyclic
// frames that the --check-config bus-load computation counts.
//
// Expected by hand from CiA 301 and the configuration (node ids 1, 2, 3, predefined COB-IDs):
// per SYNC period the SYNC 0x080 (no data), the master's RPDO1 0x201 (controlword + target
// torque, 4 bytes), the drive's TPDO1 0x181 (statusword + velocity actual, 6 bytes) and TPDO2
// 0x281 (position actual + torque actual, 6 bytes), the inclinometer's TPDO1 0x182 (slope, 2
// bytes), the I/O module's TPDO1 0x183 (inputs, 1 byte): 6 frames, 4 of them TPDOs. Before
// commissioning the drive alone sends 4 TPDOs per SYNC (0x181, 0x281, 0x381, 0x481).

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "daemon/config/can_bus_load.hpp"
#include "daemon/config/can_config.hpp"
#include "drivers/can/socketcan_bus.hpp"
#include "drivers/canopen/nmt.hpp"
#include "drivers/canopen/sync.hpp"
#include "tests/vcan/vcan_harness.hpp"
#include "tools/canopen_master/crane_master.hpp"

namespace antisway {
namespace {

using namespace vcan_test;
namespace co = drivers::canopen;

constexpr const char* kQuietScenario = R"(# written by test_vcan_unused_pdos
sensors:
  cart_velocity: {noise_std: 0.0, delay_samples: 0}
  theta: {noise_std: 0.0, delay_samples: 0}
scenario:
  buttons: []
  disturbances: []
)";

// The PDO range of the predefined connection set (CiA 301 table 41): TPDO1 0x181 .. RPDO4 0x57F.
bool is_pdo_id(unsigned id) { return id >= 0x181 && id <= 0x57F; }

// The SYNCs and the PDOs by COB-ID in lines [from, to). Whole windows rather than SYNC periods:
// in the loaded VM crane-sim's answers to one SYNC may reach the wire after the next SYNC, but
// crane-sim answers every SYNC, in order, so the totals are exact.
struct Window {
  int syncs = 0;
  std::map<unsigned, int> pdos;
};
Window count(const std::vector<DumpLine>& lines, std::size_t from, std::size_t to) {
  Window w;
  for (std::size_t i = from; i < to; ++i) {
    if (lines[i].data == "R") continue;
    const unsigned id = static_cast<unsigned>(std::stoul(lines[i].id, nullptr, 16));
    if (id == 0x080) ++w.syncs;
    if (is_pdo_id(id)) ++w.pdos[id];
  }
  return w;
}

TEST(VcanUnusedPdos, AfterCommissioningEachSyncCarriesWhatTheBusLoadCounts) {
  const std::string dir = work_dir("unused_pdos");
  const std::string scenario = dir + "/scenario.yaml";
  std::ofstream(scenario) << kQuietScenario;
  Candump candump(dir + "/candump.log");
  candump.start();
  drivers::SocketCanBus bus(interface_name());
  canopen_master::CraneMasterConfig config = canopen_master::crane_sim_master_config();
  config.node_heartbeat_timeout_ms = 1000;
  config.drive_master_timeout_ms = 2000;
  canopen_master::CraneMaster master(bus, config, realtime_ns);
  master.watch_heartbeats();
  Process sim({crane_sim_path(), "--interface", interface_name(), "--scenario", scenario,
               "--lockstep", "--extra-default-pdos"},
              dir + "/crane-sim.log");
  auto boot_ups = [&] {
    int n = 0;
    for (const auto& e : master.heartbeat_events()) n += e.kind == co::HeartbeatEventKind::kBootUp;
    return n;
  };
  ASSERT_TRUE(
      wait_until([&] { return boot_ups() == 3 || !sim.running(); }, 30'000, [&] { master.pump(); }))
      << read_file(dir + "/crane-sim.log");
  ASSERT_TRUE(sim.running());

  // Before: the drive alone operational, as it came up; a few SYNCs.
  ASSERT_EQ(bus.send(co::nmt_command_frame(co::NmtCommand::kStart, 1)), drivers::SendResult::kSent);
  co::SyncProducer sync;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(bus.send(sync.next_frame()), drivers::SendResult::kSent);
    sleep_ms(50);
    master.pump();
  }

  drivers::CommissioningOptions options;
  options.sdo_response_timeout = std::chrono::seconds(3);
  options.sdo.total_timeout = std::chrono::seconds(30);
  const auto reports = master.commission(options);
  ASSERT_EQ(reports.size(), 3u);
  for (const auto& r : reports) ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(reports[0].unused_pdos_invalid.size(), 5u);  // RPDO2..4, TPDO3..4 of the drive

  // After: 40 lockstep cycles, each waiting for the drive's TPDO1 of its SYNC.
  for (int i = 0; i < 40; ++i) {
    const std::uint64_t before = master.counters().drive_tpdo1;
    master.cycle(0, 0.0);
    ASSERT_TRUE(wait_until([&] { return master.counters().drive_tpdo1 > before; }, 5000,
                           [&] {
                             master.pump();
                             master.heartbeat();
                           }))
        << "no TPDO1 after SYNC " << i;
  }
  master.heartbeat();
  candump.stop();
  EXPECT_EQ(sim.terminate(), 0) << read_file(dir + "/crane-sim.log");

  const std::vector<DumpLine> lines = candump.lines();
  // Before: up to the drive's first SDO response (crane-sim answers frames in order, so every
  // TPDO of the earlier SYNCs precedes it). After: from the last NMT start (node 3) to the end.
  std::size_t first_response = lines.size(), last_start = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].id == "581" && first_response == lines.size()) first_response = i;
    if (lines[i].frame == "000#0103") last_start = i;
  }
  ASSERT_LT(first_response, lines.size());
  ASSERT_GT(last_start, first_response);

  const Window before = count(lines, 0, first_response);
  EXPECT_EQ(before.syncs, 5);
  EXPECT_EQ(before.pdos, (std::map<unsigned, int>{{0x181, 5}, {0x281, 5}, {0x381, 5}, {0x481, 5}}))
      << candump.path();

  // What the bus-load estimate counts per cycle for the same nodes and COB-IDs (the daemon's
  // defaults are crane-sim's), against the hand count above.
  const config::CanConfig can;
  const config::BusLoadEstimate load = config::estimate_bus_load(can, can.sync_period_s);
  std::set<unsigned> counted;
  for (const config::BusLoadFrame& f : load.frames) {
    if (f.frames_per_s == 1.0 / can.sync_period_s) counted.insert(f.cob_id);
  }
  EXPECT_EQ(counted, (std::set<unsigned>{0x080, 0x201, 0x181, 0x281, 0x182, 0x183}));

  Window after = count(lines, last_start, lines.size());
  EXPECT_EQ(after.syncs, 40);
  std::set<unsigned> seen = {0x080};
  for (const auto& [id, n] : after.pdos) seen.insert(id);
  EXPECT_EQ(seen, counted) << candump.path();  // no 0x381, 0x481, 0x301, 0x401, 0x501
  // One of each per SYNC: the master's RPDO1 before it, the drive's TPDOs (the master waited for
  // TPDO1 of the last SYNC), and the other nodes' TPDOs, of which the last SYNC's may come after
  // candump's end marker.
  EXPECT_EQ(after.pdos[0x201], after.syncs);
  EXPECT_EQ(after.pdos[0x181], after.syncs);
  EXPECT_EQ(after.pdos[0x281], after.syncs);
  for (unsigned id : {0x182u, 0x183u}) {
    EXPECT_GE(after.pdos[id], after.syncs - 1) << std::hex << id;
    EXPECT_LE(after.pdos[id], after.syncs) << std::hex << id;
  }
}

}  // namespace
}  // namespace antisway
