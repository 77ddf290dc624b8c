// Issue 12 (b) on a real SocketCAN interface: the master drives crane-sim's drive in torque mode
// (CST, 300 N) and then falls silent (a frozen or killed daemon: no RPDO, SYNC or heartbeat).
// crane-sim runs its physics on by itself (--free-run-after-ms). With RPDO1's deadline (CiA 301:
// an RPDO's event timer 0x1400:05, here 250 ms) the drive sends EMCY 0x8250 (RPDO timeout) no
// sooner than 250 ms after the last RPDO1 and quick-stops (CiA 402 0x6007 = 3) long before its
// master-heartbeat consumer (0x1016, 2000 ms) would; without the deadline it keeps the torque
// until the consumer faults it (EMCY 0x8130). Evidence: candump's frames and crane-sim's plant
// trace (drive state and force per physics step).

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <memory>
#include <sstream>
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
namespace co = drivers::canopen;
namespace cia402 = drivers::cia402;

constexpr std::uint64_t kMs = 1'000'000;
// Long enough that the lockstep master of a loaded TCG VM (which waits for each SYNC's answer)
// never stalls past it while it still sends; a 50 ms deadline was seen to trip there mid-run.
constexpr int kDeadlineMs = 250;
constexpr int kConsumerMs = 2000;

// A payload too light to swing the cart: the cart alone, 49.4 kg, 150 N of Coulomb friction.
constexpr const char* kQuietScenario = R"(# written by test_vcan_rpdo_deadline
plant:
  payload_mass_kg: 0.001
sensors:
  cart_velocity: {noise_std: 0.0, delay_samples: 0}
  theta: {noise_std: 0.0, delay_samples: 0}
scenario:
  buttons: []
  disturbances: []
)";

struct TraceRow {
  double t = 0.0, v = 0.0, force = 0.0;
  std::string state, trigger;
};

std::vector<TraceRow> read_trace(const std::string& path) {
  std::vector<TraceRow> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    if (f.size() < 8) continue;
    rows.push_back({std::stod(f[0]), std::stod(f[2]), std::stod(f[5]), f[6], f[7]});
  }
  return rows;
}

class VcanRpdoDeadline : public ::testing::Test {
 protected:
  // Commissions, writes the deadline (0 = not), enables, drives 300 N for 0.3 s of lockstep
  // cycles (about 0.9 m/s), then the master falls silent until crane-sim's drive has sent `emcy`
  // (e.g. "5082").
  void run(int deadline_ms, const std::string& emcy) {
    dir_ = work_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    const std::string scenario = dir_ + "/scenario.yaml";
    std::ofstream(scenario) << kQuietScenario;
    trace_ = dir_ + "/trace.csv";
    candump_ = std::make_unique<Candump>(dir_ + "/candump.log");
    candump_->start();
    bus_ = std::make_unique<drivers::SocketCanBus>(interface_name());
    canopen_master::CraneMasterConfig config = canopen_master::crane_sim_master_config();
    config.node_heartbeat_timeout_ms = 1000;
    config.master_heartbeat_ms = 100;
    config.drive_master_timeout_ms = kConsumerMs;
    master_ = std::make_unique<canopen_master::CraneMaster>(*bus_, config, realtime_ns);
    master_->watch_heartbeats();
    sim_ = Process({crane_sim_path(), "--interface", interface_name(), "--scenario", scenario,
                    "--lockstep", "--free-run-after-ms", "20", "--trace", trace_},
                   dir_ + "/crane-sim.log");
    ASSERT_TRUE(wait_until(
        [&] {
          int n = 0;
          for (const auto& e : master_->heartbeat_events()) {
            n += e.kind == co::HeartbeatEventKind::kBootUp;
          }
          return n == 3 || !sim_.running();
        },
        30'000, [&] { master_->pump(); }));
    ASSERT_TRUE(sim_.running()) << read_file(dir_ + "/crane-sim.log");
    drivers::CommissioningOptions options;
    options.sdo_response_timeout = std::chrono::seconds(3);
    options.sdo.total_timeout = std::chrono::seconds(30);
    for (const auto& r : master_->commission(options)) ASSERT_TRUE(r.ok) << r.error;
    if (deadline_ms != 0) {
      co::BlockingSdoOptions opt;
      opt.other_frames = [&](const drivers::CanFrame& f) { master_->dispatch(f); };
      co::SdoClient drive(*bus_, 1, 3000 * kMs);
      const co::SdoResult r =
          co::sdo_download_value(drive, 0x1400, 5, static_cast<std::uint16_t>(deadline_ms), opt);
      ASSERT_TRUE(r.ok()) << co::describe(r);
    }
    bool enabled = false;
    for (int i = 0; i < 30 && !enabled; ++i) {
      const auto step = master_->enable_step();
      enabled = step.progress == cia402::EnableSequencer::Progress::kOperationEnabled;
      if (!enabled) cycle(step.controlword, 0.0);
    }
    ASSERT_TRUE(enabled);
    // Short, so that the held torque of the second test stays below crane-sim's default speed
    // limit (10 m/s) until the consumer expires: 150 N net on 49.4 kg, about 6 m/s after 2.6 s.
    for (int i = 0; i < 300; ++i) cycle(cia402::controlword::kEnableOperation, 300.0);
    // Silence: nothing from the master until the drive reacts by itself.
    ASSERT_TRUE(wait_until(
        [&] {
          for (const DumpLine& d : candump_->lines()) {
            if (d.id == "081" && d.data.rfind(emcy, 0) == 0) return true;
          }
          return false;
        },
        30'000))
        << read_file(dir_ + "/crane-sim.log");
    sleep_ms(1500);  // the quick stop (or the coasting) runs on
    candump_->stop();
    ASSERT_EQ(sim_.terminate(), 0) << read_file(dir_ + "/crane-sim.log");
    rows_ = read_trace(trace_);
    ASSERT_FALSE(rows_.empty()) << trace_;
  }

  void cycle(std::uint16_t controlword, double force_n) {
    const std::uint64_t before = master_->counters().drive_tpdo1;
    master_->cycle(controlword, force_n);
    ASSERT_TRUE(wait_until([&] { return master_->counters().drive_tpdo1 > before; }, 5000,
                           [&] {
                             master_->pump();
                             master_->heartbeat();
                           }));
  }

  // candump time (us) of the last frame with `id`, and of the first with `id` and data `prefix`.
  std::uint64_t last_time(const std::string& id) const {
    std::uint64_t t = 0;
    for (const DumpLine& d : candump_->lines()) {
      if (d.id == id) t = d.time_us;
    }
    return t;
  }
  std::uint64_t first_time(const std::string& id, const std::string& prefix) const {
    for (const DumpLine& d : candump_->lines()) {
      if (d.id == id && d.data.rfind(prefix, 0) == 0) return d.time_us;
    }
    return 0;
  }

  // The first trace row after the last SYNC-triggered step: the silence (crane-sim may free-run
  // earlier too, whenever the loaded VM's master left more than 20 ms between two SYNCs).
  std::size_t silence_start() const {
    std::size_t last_sync = 0;
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      if (rows_[i].trigger == "sync") last_sync = i;
    }
    return last_sync + 1;
  }

  std::string dir_, trace_;
  std::unique_ptr<Candump> candump_;
  std::unique_ptr<drivers::SocketCanBus> bus_;
  std::unique_ptr<canopen_master::CraneMaster> master_;
  Process sim_;
  std::vector<TraceRow> rows_;
};

TEST_F(VcanRpdoDeadline, TheDriveQuickStopsOnItsRpdoDeadline) {
  ASSERT_NO_FATAL_FAILURE(run(kDeadlineMs, "5082"));
  // EMCY 0x8250, error register generic | communication: "081#5082110000000000".
  const std::uint64_t last_rpdo = last_time("201");
  const std::uint64_t timeout = first_time("081", "5082110000000000");
  ASSERT_GT(timeout, last_rpdo);                        // only after the master fell silent
  EXPECT_GE(timeout - last_rpdo, kDeadlineMs * 1000u);  // never before the deadline
  // It came from the deadline, not from the heartbeat consumer: the consumer's EMCY 0x8130, if
  // it came at all, came later.
  const std::uint64_t consumer = first_time("081", "3081");
  if (consumer != 0) {
    EXPECT_GT(consumer, timeout);
  }
  // The trace: quick stop, the force now braking, then at rest in Switch on disabled.
  const std::size_t free = silence_start();
  ASSERT_LT(free, rows_.size());
  // Quick stop active, then Switch on disabled at rest (0x605A = 2), all before the heartbeat
  // consumer (which keeps running: it faults the drive later, from Switch on disabled).
  std::size_t quick_stop = rows_.size(), disabled = rows_.size();
  for (std::size_t i = free; i < rows_.size(); ++i) {
    if (rows_[i].state == "Fault") break;
    if (rows_[i].state == "Quick stop active" && quick_stop == rows_.size()) quick_stop = i;
    if (rows_[i].state == "Switch on disabled" && quick_stop < i) {
      disabled = i;
      break;
    }
  }
  ASSERT_LT(quick_stop, rows_.size());
  ASSERT_LT(disabled, rows_.size());
  EXPECT_LT(std::abs(rows_[disabled].v), 0.02);
  // The ramp of 0x6085 (5 m/s^2) from the speed at the quick stop, plus the loop's lag.
  EXPECT_LE(rows_[disabled].t - rows_[quick_stop].t, std::abs(rows_[quick_stop].v) / 5.0 + 0.1);
}

TEST_F(VcanRpdoDeadline, WithoutItTheDriveHoldsItsTorqueUntilTheHeartbeatConsumer) {
  ASSERT_NO_FATAL_FAILURE(run(0, "3081"));
  EXPECT_EQ(first_time("081", "5082"), 0u);  // no RPDO timeout
  const std::uint64_t heartbeat_lost = first_time("081", "3081");
  ASSERT_GT(heartbeat_lost, last_time("77F"));
  EXPECT_GE(heartbeat_lost - last_time("77F"), kConsumerMs * 1000u);
  // Until the consumer expired the drive held 300 N and the cart sped up.
  const std::size_t free = silence_start();
  ASSERT_LT(free, rows_.size());
  std::size_t fault = rows_.size();
  for (std::size_t i = free; i < rows_.size(); ++i) {
    if (rows_[i].state == "Fault") {
      fault = i;
      break;
    }
    EXPECT_EQ(rows_[i].state, "Operation enabled") << rows_[i].t;
    EXPECT_DOUBLE_EQ(rows_[i].force, 300.0) << rows_[i].t;
  }
  ASSERT_LT(fault, rows_.size());
  EXPECT_GT(rows_[fault - 1].v, rows_[free].v + 3.0);  // 2 s at about 2.5 m/s^2
}

}  // namespace
}  // namespace antisway
