// System tests on a real SocketCAN interface (vcan0): crane-sim runs as its own process, the
// master (drivers/ through tools/canopen_master) talks to it over SocketCanBus, candump records
// the bus into the build tree (tests/vcan/work/<test>/candump.log) and cansend injects frames.
// Expected frames are written out byte by byte from CiA 301 / CiA 402 and crane-sim's data sheet.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "drivers/can/socketcan_bus.hpp"
#include "drivers/canopen/sdo_blocking.hpp"
#include "drivers/canopen/sdo_client.hpp"
#include "tests/vcan/vcan_harness.hpp"
#include "tools/canopen_master/crane_master.hpp"

namespace antisway {
namespace {

using namespace vcan_test;
using drivers::CanFrame;
namespace co = drivers::canopen;
namespace cia402 = drivers::cia402;

constexpr std::uint64_t kMs = 1'000'000;

// Timeouts for a slow (TCG) VM: commissioning and process data, not timing, are under test.
canopen_master::CraneMasterConfig vcan_master_config() {
  canopen_master::CraneMasterConfig c = canopen_master::crane_sim_master_config();
  c.node_heartbeat_ms = 100;
  c.node_heartbeat_timeout_ms = 1000;
  c.master_heartbeat_ms = 100;
  c.drive_master_timeout_ms = 2000;
  return c;
}

constexpr const char* kQuietScenario = R"(# written by test_vcan_master_crane_sim
sensors:
  cart_velocity: {noise_std: 0.0, delay_samples: 0}
  theta: {noise_std: 0.0, delay_samples: 0}
scenario:
  buttons: []
  disturbances: []
)";

class VcanMasterCraneSim : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = work_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }

  void TearDown() override {
    if (master_) master_->heartbeat();
    if (sim_.running()) {
      EXPECT_EQ(sim_.terminate(), 0) << "crane-sim did not end cleanly; log:\n"
                                     << read_file(dir_ + "/crane-sim.log");
    }
    if (candump_ && !candump_stopped_) candump_->stop();
  }

  void start(const std::string& scenario_yaml = kQuietScenario) {
    const std::string scenario = dir_ + "/scenario.yaml";
    std::ofstream(scenario) << scenario_yaml;
    candump_ = std::make_unique<Candump>(dir_ + "/candump.log");
    candump_->start();
    bus_ = std::make_unique<drivers::SocketCanBus>(interface_name());
    master_ = std::make_unique<canopen_master::CraneMaster>(*bus_, config_, monotonic_ns);
    master_->watch_heartbeats();
    sim_ = Process(
        {crane_sim_path(), "--interface", interface_name(), "--scenario", scenario, "--lockstep"},
        dir_ + "/crane-sim.log");
    const bool booted = wait_until(
        [&] { return count_events(co::HeartbeatEventKind::kBootUp) == 3 || !sim_.running(); },
        30'000, [&] { master_->pump(); });
    ASSERT_TRUE(booted && sim_.running()) << "no boot-up of crane-sim's three nodes; log:\n"
                                          << read_file(dir_ + "/crane-sim.log");
  }

  void commission() {
    drivers::CommissioningOptions options;
    options.sdo_response_timeout = std::chrono::seconds(3);
    options.sdo.total_timeout = std::chrono::seconds(30);
    const auto reports = master_->commission(options);
    ASSERT_EQ(reports.size(), 3u);
    for (const auto& r : reports) ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(*reports[1].value(0x6000, 0), 10u);
  }

  void stop_candump() {
    candump_->stop();
    candump_stopped_ = true;
  }

  int count_events(co::HeartbeatEventKind kind) const {
    int n = 0;
    for (const auto& e : master_->heartbeat_events()) n += e.kind == kind;
    return n;
  }

  // One cycle over the socket: RPDO1 + SYNC, then waits for the PDO of `wait_for` that SYNC
  // triggers (lockstep: crane-sim steps once per SYNC).
  enum class WaitFor { kDrive, kInclinometer, kInputs };
  void cycle(std::uint16_t controlword, double force_n, WaitFor wait_for = WaitFor::kDrive) {
    auto count = [&] {
      const auto& c = master_->counters();
      switch (wait_for) {
        case WaitFor::kDrive:
          return c.drive_tpdo1;
        case WaitFor::kInclinometer:
          return c.inclinometer_pdos;
        case WaitFor::kInputs:
          break;
      }
      return c.input_pdos;
    };
    const std::uint64_t before = count();
    master_->cycle(controlword, force_n);
    ASSERT_TRUE(wait_until([&] { return count() > before; }, 5000,
                           [&] {
                             master_->pump();
                             master_->heartbeat();
                           }))
        << "no PDO after SYNC";
  }

  std::string dir_;
  canopen_master::CraneMasterConfig config_ = vcan_master_config();
  std::unique_ptr<Candump> candump_;
  bool candump_stopped_ = false;
  std::unique_ptr<drivers::SocketCanBus> bus_;
  std::unique_ptr<canopen_master::CraneMaster> master_;
  Process sim_;
};

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::vector<std::string> all_frames(const Candump& dump) {
  std::vector<std::string> out;
  for (const DumpLine& d : dump.lines()) out.push_back(d.frame);
  return out;
}

// (a) Commissioning of the three nodes, seen frame by frame by candump.
TEST_F(VcanMasterCraneSim, CommissioningSeenFrameByFrameInCandump) {
  start();
  commission();
  // The drive to Operation enabled over the socket, in lockstep SYNC cycles.
  bool enabled = false;
  for (int i = 0; i < 30 && !enabled; ++i) {
    const auto step = master_->enable_step();
    enabled = step.progress == cia402::EnableSequencer::Progress::kOperationEnabled;
    if (!enabled) cycle(step.controlword, 0.0);
  }
  ASSERT_TRUE(enabled) << std::hex << master_->drive().feedback().statusword;
  cycle(cia402::controlword::kEnableOperation, 0.0);
  // Each node's next heartbeat (every 100 ms) reports operational.
  ASSERT_TRUE(wait_until(
      [&] {
        for (co::NodeId n : {1, 2, 3}) {
          if (master_->heartbeats().status(n).state != co::NmtState::kOperational) return false;
        }
        return true;
      },
      10'000,
      [&] {
        master_->pump();
        master_->heartbeat();
      }));
  stop_candump();

  // Drive, node 1: requests 0x601 and responses 0x581 (CiA 301 expedited SDO: 0x40 upload,
  // 0x43/0x4B/0x4F upload response with 4/2/1 bytes, 0x23/0x2B/0x2F download of 4/2/1 bytes,
  // 0x60 download response; index little-endian, then sub-index).
  const std::vector<std::string> expected = {
      // Identity 0x1018: vendor 0x00000A5A, product 0x402, revision 0x00010000.
      "601#4018100100000000",
      "581#431810015A0A0000",  //
      "601#4018100200000000",
      "581#4318100202040000",  //
      "601#4018100300000000",
      "581#4318100300000100",  //
      // Scaling read back: 0x6076 = 5000 mNm, 0x608F:1 = 4096, 0x6091 = 10:1, 0x6092:1 = 314159 um.
      "601#4076600000000000",
      "581#4376600088130000",  //
      "601#408F600100000000",
      "581#438F600100100000",  //
      "601#4091600100000000",
      "581#439160010A000000",  //
      "601#4091600200000000",
      "581#4391600201000000",  //
      "601#4092600100000000",
      "581#439260012FCB0400",  //
      // TPDO1 0x1800/0x1A00: COB-ID 0x181 invalid, type 1, mapping 0x6041 u16 + 0x606C i32.
      "601#2300180181010080",
      "581#6000180100000000",  //
      "601#2F00180201000000",
      "581#6000180200000000",  //
      "601#2F001A0000000000",
      "581#60001A0000000000",  //
      "601#23001A0110004160",
      "581#60001A0100000000",  //
      "601#23001A0220006C60",
      "581#60001A0200000000",  //
      "601#2F001A0002000000",
      "581#60001A0000000000",  //
      "601#2300180181010000",
      "581#6000180100000000",  //
      // TPDO2 0x1801/0x1A01: 0x281, 0x6064 i32 + 0x6077 i16.
      "601#2301180181020080",
      "581#6001180100000000",  //
      "601#2F01180201000000",
      "581#6001180200000000",  //
      "601#2F011A0000000000",
      "581#60011A0000000000",  //
      "601#23011A0120006460",
      "581#60011A0100000000",  //
      "601#23011A0210007760",
      "581#60011A0200000000",  //
      "601#2F011A0002000000",
      "581#60011A0000000000",  //
      "601#2301180181020000",
      "581#6001180100000000",  //
      // RPDO1 0x1400/0x1600: 0x201, 0x6040 u16 + 0x6071 i16 (CST).
      "601#2300140101020080",
      "581#6000140100000000",  //
      "601#2F00140201000000",
      "581#6000140200000000",  //
      "601#2F00160000000000",
      "581#6000160000000000",  //
      "601#2300160110004060",
      "581#6000160100000000",  //
      "601#2300160210007160",
      "581#6000160200000000",  //
      "601#2F00160002000000",
      "581#6000160000000000",  //
      "601#2300140101020000",
      "581#6000140100000000",  //
      // The unused PDOs: RPDO2..4 and TPDO3..4 read invalid already (0x80000301 ... 0x80000481,
      // crane-sim's defaults), RPDO5 / TPDO5 do not exist (abort 0x06020000): each scan ends.
      "601#4001140100000000",
      "581#4301140101030080",  //
      "601#4002140100000000",
      "581#4302140101040080",  //
      "601#4003140100000000",
      "581#4303140101050080",  //
      "601#4004140100000000",
      "581#8004140100000206",  //
      "601#4002180100000000",
      "581#4302180181030080",  //
      "601#4003180100000000",
      "581#4303180181040080",  //
      "601#4004180100000000",
      "581#8004180100000206",  //
      // Heartbeat producer 0x1017 = 100 ms; consumer 0x1016:1 = node 127, 2000 ms.
      "601#2B17100064000000",
      "581#6017100000000000",  //
      "601#23161001D0077F00",
      "581#6016100100000000",  //
      // Mode of operation display 0x6061 = 10 (CST, the power-on mode): no write needed.
      "601#4061600000000000",
      "581#4F6160000A000000",
  };
  EXPECT_EQ(candump_->frames_with_ids({"601", "581"}), expected);
  // NMT: pre-operational then start, node by node.
  EXPECT_EQ(candump_->frames_with_ids({"000"}),
            (std::vector<std::string>{"000#8001", "000#0101", "000#8002", "000#0102", "000#8003",
                                      "000#0103"}));
  // Inclinometer: identity, then the resolution 0x6000 = 10 (u16 upload, 0x4B).
  const auto incl = candump_->frames_with_ids({"602", "582"});
  ASSERT_GE(incl.size(), 8u);
  EXPECT_EQ(incl[0], "602#4018100100000000");
  EXPECT_EQ(incl[1], "582#431810015A0A0000");
  EXPECT_EQ(incl[6], "602#4000600000000000");
  EXPECT_EQ(incl[7], "582#4B0060000A000000");
  // Process data after the enable: SYNC without data, RPDO1 controlword 0x000F + torque 0,
  // TPDO1 statusword 0x1637 + velocity 0, TPDO2 position 0 + torque 0, inputs 0, slope 0,
  // heartbeats operational (0x05), the master's on 0x77F.
  const auto frames = all_frames(*candump_);
  for (const char* f : {"080#", "201#0F000000", "181#371600000000", "281#000000000000", "183#00",
                        "182#0000", "701#05", "702#05", "703#05", "77F#05"}) {
    EXPECT_TRUE(contains(frames, f)) << f << " not in " << candump_->path();
  }
  EXPECT_EQ(master_->drive().feedback().statusword, 0x1637);
  EXPECT_EQ(master_->counters().unknown_cob_id, 0u);
}

// (b) A button pressed with cansend on 0x203 reaches Cia401Inputs through the I/O TPDO 0x183.
TEST_F(VcanMasterCraneSim, ButtonFromCansendReachesCia401Inputs) {
  start();
  commission();
  cycle(0, 0.0, WaitFor::kInputs);
  EXPECT_EQ(master_->buttons(), (drivers::ButtonState{false, false}));
  struct Step {
    const char* cansend;
    drivers::ButtonState expected;
  };
  for (const Step& s : {Step{"203#01", {true, false}}, Step{"203#00", {false, false}},
                        Step{"203#02", {false, true}}, Step{"203#03", {false, false}},
                        Step{"203#01", {true, false}}, Step{"203#00", {false, false}}}) {
    ASSERT_EQ(cansend(s.cansend), 0);
    // The frame is on the bus when cansend returns; the next SYNC samples it.
    cycle(0, 0.0, WaitFor::kInputs);
    EXPECT_EQ(master_->buttons(), s.expected) << "after " << s.cansend;
  }
  stop_candump();
  // In candump: each 0x203 frame, then at the next SYNC the I/O module's TPDO with those bits.
  const auto f = candump_->frames_with_ids({"203", "183"});
  const std::vector<std::string> expected = {"183#00", "203#01", "183#01", "203#00", "183#00",
                                             "203#02", "183#02", "203#03", "183#03", "203#01",
                                             "183#01", "203#00", "183#00"};
  ASSERT_GE(f.size(), expected.size());
  EXPECT_EQ(std::vector<std::string>(f.end() - static_cast<long>(expected.size()), f.end()),
            expected);
  // 0x203 is crane-sim's private input, no COB-ID of this master: counted as unknown.
  EXPECT_EQ(master_->counters().unknown_cob_id, 6u);
}

// A scripted SDO server on its own socket (node 0x40, which crane-sim does not own) that
// accepts a segmented download, written from CiA 301 independently of the client.
class ScriptedDownloadServer {
 public:
  ScriptedDownloadServer() : bus_(interface_name()) {
    const drivers::CanFilter f = drivers::CanFilter::exact(0x640);
    bus_.set_filters({&f, 1});
  }
  void poll() {
    CanFrame req;
    while (bus_.receive(req)) {
      CanFrame resp;
      resp.id = 0x5C0;
      resp.len = 8;
      const std::uint8_t cmd = req.data[0];
      if ((cmd & 0xE0) == 0x20) {  // initiate download, size indicated in bytes 4..7
        indicated_ = req.data[4] | req.data[5] << 8;
        resp.data = {0x60, req.data[1], req.data[2], req.data[3], 0, 0, 0, 0};
      } else if ((cmd & 0xE0) == 0x00) {  // download segment: toggle bit 4, n bits 3..1, c bit 0
        const int n = (cmd >> 1) & 0x7;
        for (int i = 1; i < 8 - n; ++i) data_.push_back(req.data[i]);
        toggles_.push_back((cmd >> 4) & 1);
        resp.data = {static_cast<std::uint8_t>(0x20 | (cmd & 0x10)), 0, 0, 0, 0, 0, 0, 0};
      } else {
        continue;
      }
      bus_.send(resp);
    }
  }
  std::string data() const { return {data_.begin(), data_.end()}; }
  std::size_t indicated() const { return indicated_; }
  const std::vector<int>& toggles() const { return toggles_; }

 private:
  drivers::SocketCanBus bus_;
  std::vector<std::uint8_t> data_;
  std::vector<int> toggles_;
  std::size_t indicated_ = 0;
};

// (c) Segmented SDO transfers over the real socket.
TEST_F(VcanMasterCraneSim, SegmentedSdoTransfers) {
  start();
  co::BlockingSdoOptions opt;
  opt.other_frames = [&](const CanFrame& f) { master_->dispatch(f); };
  co::SdoClient drive(*bus_, 1, 3000 * kMs);
  std::vector<std::uint8_t> name;
  const co::SdoResult up = co::sdo_upload(drive, 0x1008, 0, name, opt);
  ASSERT_TRUE(up.ok()) << co::describe(up);
  EXPECT_EQ(std::string(name.begin(), name.end()), "crane-sim CiA 402 drive");
  // crane-sim has no writable string or domain object: a segmented download to the device
  // name 0x1008 (const) is refused at the initiate with 0x06010002 "write a read only object".
  const std::string text = "crane-sim CiA 402 drive";
  const co::SdoResult ro = co::sdo_download(
      drive, 0x1008, 0, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, opt);
  EXPECT_EQ(ro.outcome, co::SdoOutcome::kServerAbort);
  EXPECT_EQ(ro.abort_code, 0x06010002u) << ro.abort_text();
  // A full segmented download to a scripted server on another socket (node 0x40).
  ScriptedDownloadServer server;
  co::SdoClient other(*bus_, 0x40, 3000 * kMs);
  const std::string payload = "segmented download 1";  // 20 bytes: 7 + 7 + 6
  co::BlockingSdoOptions opt2 = opt;
  opt2.idle = [&] {
    server.poll();
    sleep_ms(1);
  };
  const co::SdoResult down = co::sdo_download(
      other, 0x2000, 0, {reinterpret_cast<const std::uint8_t*>(payload.data()), payload.size()},
      opt2);
  ASSERT_TRUE(down.ok()) << co::describe(down);
  EXPECT_EQ(server.data(), payload);
  EXPECT_EQ(server.indicated(), 20u);
  EXPECT_EQ(server.toggles(), (std::vector<int>{0, 1, 0}));
  stop_candump();
  // CiA 301 frames: initiate upload 0x40 -> 0x41 with size 23; segments 0x60/0x70 alternate,
  // the server's 0x00/0x10 segments carry 7 bytes each, the last 0x1B = toggle 1, 5 bytes
  // unused, last segment ("ve").
  EXPECT_EQ(candump_->frames_with_ids({"601", "581"}),
            (std::vector<std::string>{
                "601#4008100000000000", "581#4108100017000000",  //
                "601#6000000000000000", "581#006372616E652D73",  // "crane-s"
                "601#7000000000000000", "581#10696D2043694120",  // "im CiA "
                "601#6000000000000000", "581#0034303220647269",  // "402 dri"
                "601#7000000000000000", "581#1B76650000000000",  // "ve"
                "601#2108100017000000", "581#8008100002000106",  // refused: 0x06010002
            }));
  // Initiate download 0x21 with size 20, segments 0x00, 0x10 and the last 0x03 (toggle 0,
  // 1 byte unused, last), responses 0x60, 0x20, 0x30, 0x20.
  EXPECT_EQ(candump_->frames_with_ids({"640", "5C0"}),
            (std::vector<std::string>{
                "640#2100200014000000", "5C0#6000200000000000",  //
                "640#007365676D656E74", "5C0#2000000000000000",  // "segment"
                "640#10656420646F776E", "5C0#3000000000000000",  // "ed down"
                "640#036C6F6164203100", "5C0#2000000000000000",  // "load 1"
            }));
}

// (d) The drive's heartbeat stops (fault injection: the drive falls silent at 0.05 s of
// simulated time) and the master's consumer reports it at its timeout.
TEST_F(VcanMasterCraneSim, SilentDriveIsReportedByTheHeartbeatConsumer) {
  start(std::string(kQuietScenario) + "faults:\n  - {at_s: 0.05, node: drive, kind: silent}\n");
  commission();
  // 60 SYNCs: the fault starts at step 50; the inclinometer's PDO paces the cycles.
  for (int i = 0; i < 60; ++i) cycle(0, 0.0, WaitFor::kInclinometer);
  std::vector<co::HeartbeatEvent> timeouts;
  std::uint64_t reported_at = 0;
  ASSERT_TRUE(wait_until(
      [&] {
        timeouts = master_->check_heartbeats();
        reported_at = monotonic_ns();
        return !timeouts.empty();
      },
      20'000,
      [&] {
        master_->pump();
        master_->heartbeat();
      }));
  ASSERT_EQ(timeouts.size(), 1u);
  EXPECT_EQ(timeouts[0].node, 1);
  const std::uint64_t timeout_ns = config_.node_heartbeat_timeout_ms * kMs;
  const std::uint64_t last_hb = master_->heartbeats().status(1).last_heartbeat_ns;
  EXPECT_EQ(timeouts[0].time_ns, last_hb + timeout_ns);  // the deadline of the consumer time
  EXPECT_GE(reported_at, last_hb + timeout_ns);          // not before it
  EXPECT_FALSE(master_->heartbeats().status(2).timed_out);
  EXPECT_FALSE(master_->heartbeats().status(3).timed_out);
  stop_candump();
  // The consumer's time of the last heartbeat is the kernel's receive time stamp of the last
  // 0x701 frame, which candump shows too (microseconds, CLOCK_REALTIME); SocketCanBus hands it
  // over on CLOCK_MONOTONIC, so candump's is moved by the clocks' offset, read here the way the
  // bus reads it (drivers/can/rx_clock.hpp). Both offset readings may be off by the gap between
  // two clock reads (microseconds, more in the emulated VM): 100 us.
  std::uint64_t last_701_us = 0;
  for (const DumpLine& d : candump_->lines()) {
    if (d.id == "701") last_701_us = d.time_us;
  }
  ASSERT_NE(last_701_us, 0u);
  const std::uint64_t mono_before = monotonic_ns();
  const std::uint64_t real = realtime_ns();
  const std::uint64_t mono_after = monotonic_ns();
  const double offset_us =
      (static_cast<double>(real) - (static_cast<double>(mono_before) + mono_after) / 2) / 1000;
  EXPECT_NEAR(static_cast<double>(last_701_us) - offset_us, static_cast<double>(last_hb) / 1000,
              100.0);
}

// (d') The whole crane-sim process stopped with SIGSTOP: all three nodes time out, and after
// SIGCONT their heartbeats come back (kRecovered).
TEST_F(VcanMasterCraneSim, StoppedCraneSimProcessTimesOutAllNodesAndRecovers) {
  start();
  commission();
  cycle(0, 0.0);
  sim_.signal(SIGSTOP);
  std::vector<co::NodeId> timed_out;
  ASSERT_TRUE(wait_until(
      [&] {
        for (const auto& e : master_->check_heartbeats()) timed_out.push_back(e.node);
        return timed_out.size() >= 3;
      },
      20'000, [&] { master_->pump(); }));
  std::sort(timed_out.begin(), timed_out.end());
  EXPECT_EQ(timed_out, (std::vector<co::NodeId>{1, 2, 3}));
  sim_.signal(SIGCONT);
  ASSERT_TRUE(wait_until([&] { return count_events(co::HeartbeatEventKind::kRecovered) >= 3; },
                         20'000,
                         [&] {
                           master_->pump();
                           master_->heartbeat();
                         }));
}

// (e) Malformed frames from cansend are counted and logged by the master; nothing crashes.
TEST_F(VcanMasterCraneSim, MalformedFramesAreCountedAndNothingCrashes) {
  start();
  for (const char* f : {"181#0102",      // drive TPDO1 with 2 bytes instead of 6
                        "181#R",         // RTR on the drive's TPDO1
                        "281#01020304",  // drive TPDO2 with 4 bytes instead of 6
                        "182#010203",    // inclinometer slope with 3 bytes instead of 2
                        "183#",          // I/O inputs with no byte
                        "123#DEADBEEF",  // no COB-ID of the predefined connection set in use
                        "555#00",        // RPDO4 of node 0x55: nobody's
                        "081#0102",      // EMCY of node 1 with 2 bytes instead of 8
                        "701#0501"}) {   // heartbeat with 2 bytes
    ASSERT_EQ(cansend(f), 0) << f;
  }
  const auto& c = master_->counters();
  ASSERT_TRUE(wait_until(
      [&] {
        return c.drive_malformed == 3 && c.inclinometer_malformed == 1 && c.inputs_malformed == 1 &&
               c.unknown_cob_id == 2 && c.emcy_malformed == 1 && c.heartbeat_malformed == 1;
      },
      5000, [&] { master_->pump(); }))
      << "drive " << c.drive_malformed << " incl " << c.inclinometer_malformed << " io "
      << c.inputs_malformed << " unknown " << c.unknown_cob_id << " emcy " << c.emcy_malformed
      << " hb " << c.heartbeat_malformed;
  EXPECT_EQ(master_->drive().malformed_frames(), 3u);
  EXPECT_EQ(master_->inclinometer().malformed_frames(), 1u);
  EXPECT_EQ(master_->inputs().malformed_frames(), 1u);
  EXPECT_FALSE(master_->drive().feedback().have_status);  // nothing malformed was used

  // Toggle-bit error in a segmented upload: the master's SdoClient asks node 0x42 (not
  // crane-sim's), and cansend plays the server: initiate response "segmented, 20 bytes", then
  // a first segment with the toggle bit set although CiA 301 starts with 0.
  drivers::SocketCanBus server_view(interface_name());
  const drivers::CanFilter f642 = drivers::CanFilter::exact(0x642);
  server_view.set_filters({&f642, 1});
  co::SdoClient client(*bus_, 0x42, 5000 * kMs);
  co::BlockingSdoOptions opt;
  opt.other_frames = [&](const CanFrame& f) { master_->dispatch(f); };
  opt.idle = [&] {
    CanFrame req;
    while (server_view.receive(req)) {
      if (req.data[0] == 0x40) {
        EXPECT_EQ(cansend("5C2#4108100014000000"), 0);
      }
      if (req.data[0] == 0x60) {
        EXPECT_EQ(cansend("5C2#1061626364656667"), 0);
      }
    }
    sleep_ms(1);
  };
  std::vector<std::uint8_t> data;
  const co::SdoResult r = co::sdo_upload(client, 0x1008, 0, data, opt);
  EXPECT_EQ(r.outcome, co::SdoOutcome::kProtocolError) << co::describe(r);
  EXPECT_EQ(r.abort_code, 0x05030000u);  // toggle bit not alternated
  EXPECT_EQ(client.counters().malformed_frames, 1u);
  EXPECT_EQ(client.counters().aborts_sent, 1u);
  EXPECT_STRNE(client.last_malformed_reason(), "");

  // crane-sim is still alive and answers: device type of the drive, CiA 402 servo.
  ASSERT_TRUE(sim_.running());
  co::SdoClient drive(*bus_, 1, 3000 * kMs);
  std::uint32_t device_type = 0;
  ASSERT_TRUE(co::sdo_upload_value(drive, 0x1000, 0, device_type, opt).ok());
  EXPECT_EQ(device_type, 0x00020192u);
  stop_candump();
  // The client's abort on the wire: 0x80, the object, code 0x05030000 little-endian.
  EXPECT_EQ(candump_->frames_with_ids({"642", "5C2"}),
            (std::vector<std::string>{"642#4008100000000000", "5C2#4108100014000000",
                                      "642#6000000000000000", "5C2#1061626364656667",
                                      "642#8008100000000305"}));
}

}  // namespace
}  // namespace antisway
