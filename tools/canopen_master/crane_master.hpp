#pragma once
// A small CANopen master for scripted checks of the crane's three nodes (CiA 402 drive, CiA 410
// inclinometer, CiA 401 I/O module) on any CanBus: the in-process bus in the integration test,
// SocketCanBus("vcan0") in the vcan tests, against crane-sim. It only wires the drivers/ parts
// together: commissioning plans from one configuration, a frame dispatcher that routes every
// received frame (route_frame, as the daemon's loop does) to the device drivers, the heartbeat
// consumer and the EMCY decoder and counts (and logs) what nobody claims or what is malformed,
// and one communication cycle (RPDO1, SYNC, master heartbeat). It is not the daemon: no threads, no
// real-time care; time comes from a clock function so the in-process test can run on simulated
// time.
//
// Header-only on purpose: tools/CMakeLists.txt (not ours) has no glob for tools/canopen_master.

#include <spdlog/spdlog.h>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "drivers/can/can_bus.hpp"
#include "drivers/canopen/cob_id.hpp"
#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/frame_router.hpp"
#include "drivers/canopen/heartbeat.hpp"
#include "drivers/canopen/nmt.hpp"
#include "drivers/canopen/sync.hpp"
#include "drivers/devices/cia402_drive.hpp"
#include "drivers/devices/cia402_state.hpp"
#include "drivers/devices/cia410_inclinometer.hpp"
#include "drivers/devices/commissioning.hpp"
#include "drivers/devices/operator_inputs.hpp"

namespace antisway::canopen_master {

namespace co = drivers::canopen;

struct CraneMasterConfig {
  co::NodeId master_node = 127;  // the node id of the master's own heartbeat (0x700 + 127)
  drivers::Cia402DriveConfig drive;
  drivers::Cia410InclinometerConfig inclinometer;
  drivers::Cia401InputsConfig inputs;
  drivers::IdentityCheck drive_identity, inclinometer_identity, io_identity;
  std::uint16_t node_heartbeat_ms = 50;           // 0x1017 written to each node
  std::uint16_t node_heartbeat_timeout_ms = 250;  // the master's consumer time per node
  std::uint16_t master_heartbeat_ms = 50;         // the master's producer period
  std::uint16_t drive_master_timeout_ms = 200;    // 0x1016 of the drive: the master's heartbeat
};

// What the master expects of crane-sim, from crane-sim's data sheet (tools/crane_sim/*.hpp):
// 4096 increments per motor revolution, gear 10:1, wheel radius 0.05 m, rated torque 5000 mNm,
// vendor 0x00000A5A, product codes 0x402 / 0x410 / 0x401, revision 0x00010000; CST.
inline CraneMasterConfig crane_sim_master_config() {
  CraneMasterConfig c;
  c.drive.node = 1;
  c.drive.mode = drivers::cia402::Mode::kCyclicSynchronousTorque;
  c.drive.scaling.counts_per_motor_revolution = 4096;
  c.drive.scaling.gear_ratio = 10.0;
  c.drive.scaling.wheel_radius_m = 0.05;
  c.drive.scaling.rated_torque_mnm = 5000;
  c.inclinometer.node = 2;
  c.inclinometer.resolution_millideg = 10;  // overwritten by the value read from 0x6000
  c.inclinometer.stale_after_ns = 1'000'000'000;
  c.inputs.node = 3;
  c.inputs.forward_bit = 0;
  c.inputs.backward_bit = 1;
  c.inputs.debounce_samples = 1;
  c.inputs.stale_after_ns = 0;  // the tests send SYNCs irregularly
  c.drive_identity = {0x00000A5A, 0x402, 0x00010000};
  c.inclinometer_identity = {0x00000A5A, 0x410, 0x00010000};
  c.io_identity = {0x00000A5A, 0x401, 0x00010000};
  return c;
}

// The drive's plan: identity, the scaling objects read back (so that the master can check its
// configured scaling against the drive's), TPDO1/TPDO2/RPDO1, heartbeat producer, the drive
// consuming the master's heartbeat, the mode of operation, NMT start.
inline drivers::NodeCommissioning drive_plan(const CraneMasterConfig& c) {
  drivers::NodeCommissioning p;
  p.name = "drive";
  p.node = c.drive.node;
  p.identity = c.drive_identity;
  p.reads = {{0x6076, 0, 4, "motor rated torque"},
             {0x608F, 1, 4, "position encoder resolution (increments)"},
             {0x6091, 1, 4, "gear ratio (motor revolutions)"},
             {0x6091, 2, 4, "gear ratio (shaft revolutions)"},
             {0x6092, 1, 4, "feed constant (um)"}};
  p.pdos = drivers::cia402_pdos(c.drive);
  p.heartbeat_producer_ms = c.node_heartbeat_ms;
  p.heartbeat_consumers = {{c.master_node, c.drive_master_timeout_ms}};
  p.mode_of_operation = static_cast<std::int8_t>(c.drive.mode);
  return p;
}

inline drivers::NodeCommissioning inclinometer_plan(const CraneMasterConfig& c) {
  drivers::NodeCommissioning p;
  p.name = "inclinometer";
  p.node = c.inclinometer.node;
  p.identity = c.inclinometer_identity;
  p.reads = {{0x6000, 0, 2, "slope resolution"}};
  p.pdos = drivers::cia410_pdos(c.inclinometer.tpdo1_cob_id);
  p.heartbeat_producer_ms = c.node_heartbeat_ms;
  return p;
}

inline drivers::NodeCommissioning io_plan(const CraneMasterConfig& c) {
  drivers::NodeCommissioning p;
  p.name = "I/O module";
  p.node = c.inputs.node;
  p.identity = c.io_identity;
  p.pdos = drivers::cia401_pdos(c.inputs.tpdo1_cob_id);
  p.heartbeat_producer_ms = c.node_heartbeat_ms;
  return p;
}

struct MasterCounters {
  std::uint64_t frames = 0;
  std::uint64_t unknown_cob_id = 0;   // no driver of this master claims the identifier
  std::uint64_t drive_malformed = 0;  // TPDO1/TPDO2 of the drive with a wrong length / RTR
  std::uint64_t inclinometer_malformed = 0;
  std::uint64_t inputs_malformed = 0;
  std::uint64_t emcy_malformed = 0;
  std::uint64_t heartbeat_malformed = 0;
  std::uint64_t sdo_outside_transfer = 0;  // SDO responses seen while no transfer runs
  std::uint64_t tx_refused = 0;
  // Good PDOs decoded, per driver.
  std::uint64_t drive_tpdo1 = 0, drive_tpdo2 = 0, inclinometer_pdos = 0, input_pdos = 0;
};

class CraneMaster {
 public:
  using Clock = std::function<std::uint64_t()>;

  CraneMaster(drivers::CanBus& bus, const CraneMasterConfig& config, Clock clock)
      : bus_(bus),
        config_(config),
        clock_(std::move(clock)),
        drive_(config.drive),
        inclinometer_(config.inclinometer),
        inputs_(config.inputs),
        heartbeat_producer_(config.master_node,
                            std::uint64_t{config.master_heartbeat_ms} * 1'000'000u) {}

  // Watches the three nodes' heartbeats, armed now (a node that never appears is reported too).
  void watch_heartbeats() {
    const std::uint64_t timeout_ns = std::uint64_t{config_.node_heartbeat_timeout_ms} * 1'000'000u;
    const std::uint64_t now = clock_();
    for (co::NodeId n : {config_.drive.node, config_.inclinometer.node, config_.inputs.node}) {
      heartbeats_.watch(n, timeout_ns, now);
    }
  }

  // Commissions drive, inclinometer and I/O module in that order; stops at the first failure.
  // Frames that arrive meanwhile go through dispatch(). The inclinometer's resolution read from
  // 0x6000 is applied to the driver.
  std::vector<drivers::CommissioningReport> commission(drivers::CommissioningOptions options) {
    options.sdo.other_frames = [this](const drivers::CanFrame& f) { dispatch(f); };
    std::vector<drivers::CommissioningReport> reports;
    for (const drivers::NodeCommissioning& plan :
         {drive_plan(config_), inclinometer_plan(config_), io_plan(config_)}) {
      reports.push_back(drivers::commission_node(bus_, plan, options));
      const drivers::CommissioningReport& r = reports.back();
      if (!r.ok) {
        spdlog::error("commissioning: {}", r.error);
        break;
      }
      if (plan.node == config_.inclinometer.node) {
        if (auto res = r.value(0x6000, 0); res && *res != 0) {
          inclinometer_.set_resolution(static_cast<std::uint16_t>(*res));
        }
      }
    }
    return reports;
  }

  // Receives and dispatches every waiting frame; returns how many.
  std::size_t pump() {
    std::size_t n = 0;
    drivers::CanFrame f;
    while (bus_.receive(f)) {
      dispatch(f);
      ++n;
    }
    return n;
  }

  void dispatch(const drivers::CanFrame& frame) {
    const std::uint64_t now = clock_();
    ++counters_.frames;
    const co::RoutedFrame routed = co::route_frame(frame);
    switch (routed.service) {
      case co::FrameService::kExtended:
        return unknown(frame);
      case co::FrameService::kErrorControl:
        return on_error_control(frame, now);
      case co::FrameService::kEmcy:
        return on_emcy(frame, now);
      default:  // PDOs (their COB-IDs are configurable), then SDO responses and the rest
        break;
    }
    const std::uint32_t id = frame.id;
    switch (drive_.on_frame(frame, now)) {
      case drivers::DriveFrameStatus::kTpdo1:
        ++counters_.drive_tpdo1;
        return;
      case drivers::DriveFrameStatus::kTpdo2:
        ++counters_.drive_tpdo2;
        return;
      case drivers::DriveFrameStatus::kMalformed:
        ++counters_.drive_malformed;
        spdlog::warn("master: drive PDO 0x{:03X} malformed (DLC {}{})", id, frame.len,
                     frame.rtr ? ", RTR" : "");
        return;
      case drivers::DriveFrameStatus::kNotForThisDrive:
        break;
    }
    switch (inclinometer_.on_frame(frame, now)) {
      case drivers::InclinometerFrameStatus::kSlope:
        ++counters_.inclinometer_pdos;
        return;
      case drivers::InclinometerFrameStatus::kMalformed:
        ++counters_.inclinometer_malformed;
        spdlog::warn("master: inclinometer PDO 0x{:03X} malformed (DLC {}{})", id, frame.len,
                     frame.rtr ? ", RTR" : "");
        return;
      case drivers::InclinometerFrameStatus::kNotForThisDevice:
        break;
    }
    switch (inputs_.on_frame(frame, now)) {
      case drivers::InputFrameStatus::kSample:
        ++counters_.input_pdos;
        buttons_ = inputs_.update(now);
        return;
      case drivers::InputFrameStatus::kMalformed:
        ++counters_.inputs_malformed;
        spdlog::warn("master: I/O PDO 0x{:03X} malformed (DLC {}{})", id, frame.len,
                     frame.rtr ? ", RTR" : "");
        return;
      case drivers::InputFrameStatus::kNotForThisDevice:
        break;
    }
    if (routed.service == co::FrameService::kSdoResponse) {
      ++counters_.sdo_outside_transfer;
      spdlog::warn("master: SDO response on 0x{:03X} while no transfer runs", id);
      return;
    }
    unknown(frame);
  }

  // One communication cycle: RPDO1 (controlword, force, velocity for CSV), SYNC, and the
  // master's heartbeat when due and enabled. Synchronous RPDOs take effect at this SYNC.
  void cycle(std::uint16_t controlword, double force_n, double velocity_mps = 0.0) {
    drivers::CanFrame rpdo;
    if (drive_.encode_rpdo1(controlword, force_n, velocity_mps, rpdo) !=
        drivers::CommandStatus::kNotANumber) {
      send(rpdo);
    }
    send(sync_.next_frame());
    heartbeat();
  }

  // The master's heartbeat when due (and enabled), without a cycle.
  void heartbeat() {
    if (!heartbeat_enabled_) return;
    if (auto hb = heartbeat_producer_.poll(clock_(), co::NmtState::kOperational)) send(*hb);
  }

  // Heartbeat timeouts as of now, appended to heartbeat_events() and returned.
  std::vector<co::HeartbeatEvent> check_heartbeats() {
    std::array<co::HeartbeatEvent, 8> buf{};
    const std::size_t n = heartbeats_.check_timeouts(clock_(), buf);
    std::vector<co::HeartbeatEvent> out(buf.begin(), buf.begin() + static_cast<long>(n));
    for (const co::HeartbeatEvent& e : out) {
      log_heartbeat(e);
      heartbeat_events_.push_back(e);
    }
    return out;
  }

  // The controlword the enable sequencer wants for the latest statusword, at the master's time.
  drivers::cia402::EnableSequencer::Step enable_step() {
    const drivers::DriveFeedback& fb = drive_.feedback();
    return sequencer_.next(static_cast<std::int64_t>(clock_()),
                           fb.have_status ? std::optional(fb.statusword) : std::nullopt);
  }

  bool send(const drivers::CanFrame& f) {
    if (bus_.send(f) == drivers::SendResult::kSent) return true;
    ++counters_.tx_refused;
    return false;
  }

  void set_heartbeat_enabled(bool on) { heartbeat_enabled_ = on; }
  const drivers::Cia402Drive& drive() const { return drive_; }
  const drivers::Cia410Inclinometer& inclinometer() const { return inclinometer_; }
  drivers::Cia401Inputs& inputs() { return inputs_; }
  drivers::ButtonState buttons() const { return buttons_; }
  const co::HeartbeatConsumer& heartbeats() const { return heartbeats_; }
  const std::vector<co::HeartbeatEvent>& heartbeat_events() const { return heartbeat_events_; }
  const std::vector<co::Emcy>& emcys() const { return emcys_; }
  const MasterCounters& counters() const { return counters_; }
  const CraneMasterConfig& config() const { return config_; }
  std::uint64_t now() const { return clock_(); }

 private:
  void on_error_control(const drivers::CanFrame& frame, std::uint64_t now) {
    const std::uint64_t before = heartbeats_.malformed_frames();
    if (auto e = heartbeats_.on_frame(frame, now)) {
      log_heartbeat(*e);
      heartbeat_events_.push_back(*e);
    }
    if (heartbeats_.malformed_frames() != before) ++counters_.heartbeat_malformed;
  }

  void on_emcy(const drivers::CanFrame& frame, std::uint64_t now) {
    const co::EmcyDecodeResult r = co::decode_emcy(frame);
    if (r.status == co::EmcyDecodeStatus::kOk) {
      co::Emcy e = r.emcy;
      if (e.timestamp_ns == 0) e.timestamp_ns = now;
      spdlog::warn("master: {}", co::describe(e));
      emcys_.push_back(e);
    } else {
      ++counters_.emcy_malformed;
      spdlog::warn("master: malformed EMCY on 0x{:03X}: {}", frame.id, r.reason);
    }
  }

  void unknown(const drivers::CanFrame& frame) {
    ++counters_.unknown_cob_id;
    spdlog::warn("master: frame on unknown COB-ID 0x{:03X} (DLC {}) ignored", frame.id, frame.len);
  }

  static void log_heartbeat(const co::HeartbeatEvent& e) {
    if (e.kind == co::HeartbeatEventKind::kTimeout ||
        e.kind == co::HeartbeatEventKind::kMalformed) {
      spdlog::warn("master: node {} heartbeat {}{}", e.node, co::to_string(e.kind),
                   e.reason[0] ? std::string(": ") + e.reason : std::string());
    } else {
      spdlog::info("master: node {} heartbeat {} ({})", e.node, co::to_string(e.kind),
                   e.state ? co::to_string(*e.state) : "-");
    }
  }

  drivers::CanBus& bus_;
  CraneMasterConfig config_;
  Clock clock_;
  drivers::Cia402Drive drive_;
  drivers::Cia410Inclinometer inclinometer_;
  drivers::Cia401Inputs inputs_;
  drivers::ButtonState buttons_{};
  co::HeartbeatConsumer heartbeats_;
  co::HeartbeatProducer heartbeat_producer_;
  bool heartbeat_enabled_ = true;
  co::SyncProducer sync_;
  drivers::cia402::EnableSequencer sequencer_;
  std::vector<co::HeartbeatEvent> heartbeat_events_;
  std::vector<co::Emcy> emcys_;
  MasterCounters counters_;
};

}  // namespace antisway::canopen_master
