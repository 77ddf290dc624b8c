// The master side (drivers/: commissioning, NMT, SYNC, CiA 402/410/401 drivers, heartbeat,
// EMCY, SDO) against crane-sim's three nodes on the in-process bus, in lockstep on simulated
// time. The two sides were written independently; the expected values come from CiA 301/402
// (frame bytes, statuswords) and from closed-form mechanics (a constant force on a free cart,
// a pendulum hanging from a uniformly accelerated cart), never from either side's code.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "drivers/can/inproc_bus.hpp"
#include "drivers/canopen/emcy.hpp"
#include "drivers/canopen/sdo_blocking.hpp"
#include "drivers/canopen/sdo_client.hpp"
#include "tools/canopen_master/crane_master.hpp"
#include "tools/crane_sim/crane_sim.hpp"
#include "tools/crane_sim/sim_scenario.hpp"

namespace antisway {
namespace {

using drivers::CanFrame;
namespace co = drivers::canopen;
namespace cia402 = drivers::cia402;

constexpr std::uint64_t kMs = 1'000'000;
constexpr double kDt = 0.001;

// A free cart: no friction, no disturbance, no noise or delay, a payload so light that the rope
// does not push back on the cart (mp/mc = 2e-5) and no rope damping, so that the cart follows
// x'' = F/m and the pendulum th'' = -(g sin th + a cos th)/l exactly enough for closed forms.
crane_sim::SimScenario free_cart_scenario() {
  crane_sim::SimScenario s = crane_sim::paper_sim_scenario();
  s.plant.crane.payload_mass_kg = 1e-3;
  s.plant.crane.cart_viscous_friction_ns_per_m = 0.0;
  s.plant.crane.rope_damping_nms_per_rad = 0.0;
  s.plant.coulomb_static_n = 0.0;
  s.plant.coulomb_sliding_n = 0.0;
  s.sensors.cart_position = {0.0, 0.0, 0};
  s.sensors.cart_velocity = {0.0, 0.0, 0};
  s.sensors.theta = {0.0, 0.0, 0};
  s.buttons.clear();
  s.disturbances.clear();
  s.faults.clear();
  return s;
}

struct SeenFrame {
  CanFrame frame;
  std::string sender;
  std::uint64_t time_ns;  // simulated time when it was on the bus
};

class MasterMeetsCraneSim : public ::testing::Test {
 protected:
  void start(const crane_sim::SimScenario& scenario) {
    master_ep_ = bus_.attach("master", 1 << 16);
    sim_ep_ = bus_.attach("crane-sim", 1 << 16);
    sim_ =
        std::make_unique<crane_sim::CraneSim>(*sim_ep_, scenario, crane_sim::Stepping::kLockstep);
    // The bus observer plays candump and lets crane-sim answer every master frame at once.
    bus_.set_observer([this](const CanFrame& f, const std::string& sender) {
      seen_.push_back({f, sender, now_});
      if (sender == "master") sim_->poll(now_);
    });
    master_ = std::make_unique<canopen_master::CraneMaster>(*master_ep_, config_,
                                                            [this] { return now_; });
    master_->watch_heartbeats();
    sim_->power_on(now_);
    master_->pump();
  }

  void commission() {
    drivers::CommissioningOptions options;
    const auto reports = master_->commission(options);
    ASSERT_EQ(reports.size(), 3u);
    for (const auto& r : reports) ASSERT_TRUE(r.ok) << r.error;
    reports_ = reports;
  }

  // One lockstep cycle on simulated time: 1 ms passes, the master sends RPDO1 + SYNC (+ its
  // heartbeat when due), crane-sim steps and answers, the master dispatches what came back.
  void cycle(std::uint16_t controlword, double force_n) {
    now_ += kMs;
    master_->cycle(controlword, force_n);
    sim_->poll(now_);  // node timers (heartbeats) also without a master frame
    master_->pump();
  }

  // Runs the enable sequencer until Operation enabled; returns the cycles it took.
  int enable_drive() {
    for (int i = 0; i < 50; ++i) {
      const auto step = master_->enable_step();
      if (step.progress == cia402::EnableSequencer::Progress::kOperationEnabled) return i;
      cycle(step.controlword, 0.0);
    }
    ADD_FAILURE() << "drive not enabled, statusword 0x" << std::hex
                  << master_->drive().feedback().statusword;
    return -1;
  }

  std::vector<SeenFrame> frames_with_id(std::uint32_t id) const {
    std::vector<SeenFrame> out;
    for (const SeenFrame& s : seen_) {
      if (s.frame.id == id) out.push_back(s);
    }
    return out;
  }

  canopen_master::CraneMasterConfig config_ = canopen_master::crane_sim_master_config();
  drivers::InprocBus bus_;
  std::unique_ptr<drivers::InprocBus::Endpoint> master_ep_, sim_ep_;
  std::unique_ptr<crane_sim::CraneSim> sim_;
  std::unique_ptr<canopen_master::CraneMaster> master_;
  std::vector<SeenFrame> seen_;
  std::vector<drivers::CommissioningReport> reports_;
  std::uint64_t now_ = 1000 * kMs;
};

std::vector<std::uint8_t> bytes(const CanFrame& f) {
  return {f.data.begin(), f.data.begin() + f.len};
}

TEST_F(MasterMeetsCraneSim, CommissioningReadsIdentityAndScalingAndMapsThePdos) {
  start(free_cart_scenario());
  // Boot-up of the three nodes (CiA 301: 0x700 + node, one byte 0x00) reached the consumer.
  int boot_ups = 0;
  for (const auto& e : master_->heartbeat_events())
    boot_ups += e.kind == co::HeartbeatEventKind::kBootUp;
  EXPECT_EQ(boot_ups, 3);
  commission();
  const auto& drive = reports_[0];
  EXPECT_EQ(drive.vendor_id, 0x00000A5Au);
  EXPECT_EQ(drive.product_code, 0x402u);
  // The drive's scaling objects against the master's configured scaling: increments per metre
  // = 0x608F:1 * 0x6091:1 / 0x6091:2 / (0x6092:1 um), rated torque 0x6076 in mNm.
  const double increments = *drive.value(0x608F, 1);
  const double gear = double(*drive.value(0x6091, 1)) / double(*drive.value(0x6091, 2));
  const double feed_m = double(*drive.value(0x6092, 1)) * 1e-6;
  EXPECT_EQ(*drive.value(0x6076, 0), 5000u);
  EXPECT_NEAR(increments * gear / feed_m, master_->drive().scaling().counts_per_metre(), 1.0);
  EXPECT_DOUBLE_EQ(master_->drive().scaling().newton_per_per_mille(), 1.0);  // 5 Nm*1e-3*10/0.05
  EXPECT_EQ(reports_[0].mode_displayed, 10);
  EXPECT_EQ(*reports_[1].value(0x6000, 0), 10u);  // 0.01 deg per count
  // After commissioning every node is operational and reports it in its heartbeat.
  for (std::uint8_t n = 1; n <= 3; ++n) {
    EXPECT_EQ(sim_->node(static_cast<crane_sim::SimDevice>(n - 1)).nmt_state(),
              co::NmtState::kOperational)
        << "node " << int(n);
  }
  // The drive received the mapping the master wrote (CiA 301: sub 0 = count, 0xIIIISSLL).
  crane_sim::ObjectDictionary& od = sim_->drive().od();
  EXPECT_EQ(od.at(0x1A00, 0).value, 2);
  EXPECT_EQ(od.at(0x1A00, 1).value, 0x60410010);
  EXPECT_EQ(od.at(0x1A00, 2).value, 0x606C0020);
  EXPECT_EQ(od.at(0x1A01, 1).value, 0x60640020);
  EXPECT_EQ(od.at(0x1A01, 2).value, 0x60770010);
  EXPECT_EQ(od.at(0x1600, 1).value, 0x60400010);
  EXPECT_EQ(od.at(0x1600, 2).value, 0x60710010);
  EXPECT_EQ(od.at(0x1800, 1).value, 0x181);       // valid (bit 31 clear)
  EXPECT_EQ(od.at(0x1800, 2).value, 1);           // synchronous, every SYNC
  EXPECT_EQ(od.at(0x1016, 1).value, 0x007F00C8);  // consumes node 127's heartbeat, 200 ms
  EXPECT_EQ(od.at(0x1017, 0).value, 50);
  EXPECT_EQ(master_->counters().unknown_cob_id, 0u);
}

TEST_F(MasterMeetsCraneSim, ConstantForceInCstMovesTheCartAsFOverM) {
  const crane_sim::SimScenario scenario = free_cart_scenario();
  start(scenario);
  commission();
  ASSERT_GE(enable_drive(), 0);
  // CiA 402: operation enabled = xxxx xxxx x01x 0111 under mask 0x6F; crane-sim adds voltage
  // enabled (bit 4), remote (9), target reached (10) and "follows the command" (12): 0x1637.
  EXPECT_EQ(master_->drive().feedback().statusword, 0x1637);
  EXPECT_EQ(master_->drive().feedback().state, cia402::State::kOperationEnabled);
  EXPECT_EQ(master_->drive().feedback().position_m, 0.0);

  const double force_n = 20.0;
  const double mass_kg = scenario.plant.crane.cart_mass_kg + scenario.plant.crane.payload_mass_kg;
  const double g = scenario.plant.crane.gravity_mps2, l = scenario.plant.crane.rope_length_m;
  const double accel = force_n / mass_kg;
  // The pendulum from rest under a constant cart acceleration a swings about -atan(a/g) with
  // that amplitude, at the frequency of the tilted effective gravity sqrt(g^2+a^2)/l.
  const double phi = std::atan(accel / g);
  const double omega = std::sqrt(std::sqrt(g * g + accel * accel) / l);
  const int cycles = 1000;
  double worst_angle_error = 0.0;
  for (int k = 1; k <= cycles; ++k) {
    cycle(cia402::controlword::kEnableOperation, force_n);
    const double t = k * kDt;  // the force acts from the SYNC of cycle 1
    const auto& fb = master_->drive().feedback();
    ASSERT_EQ(fb.state, cia402::State::kOperationEnabled) << "cycle " << k;
    // 130380 increments per metre: position and velocity quantised to 7.7 um (/s).
    ASSERT_NEAR(fb.position_m, 0.5 * accel * t * t, 2e-5) << "cycle " << k;
    ASSERT_NEAR(fb.velocity_mps, accel * t, 2e-5) << "cycle " << k;
    ASSERT_DOUBLE_EQ(fb.force_n, force_n) << "cycle " << k;  // 20 per mille of 5 Nm = 20 N
    const auto angle = master_->inclinometer().read(now_);
    ASSERT_TRUE(angle.ok()) << drivers::to_string(angle.status);
    const double expected_theta = -phi * (1.0 - std::cos(omega * t));
    worst_angle_error = std::max(worst_angle_error, std::abs(angle.angle_rad - expected_theta));
  }
  // Quantisation 0.01 deg = 1.7e-4 rad (half of it at worst), the closed form's error O(phi^3).
  EXPECT_LT(worst_angle_error, 3e-4);
  // Half a period later (t = 1 s, omega t = 2.56 rad) the angle is well away from zero.
  EXPECT_LT(master_->inclinometer().read(now_).angle_rad, -0.05);
  EXPECT_EQ(master_->counters().drive_malformed, 0u);
  EXPECT_EQ(master_->counters().unknown_cob_id, 0u);
}

TEST_F(MasterMeetsCraneSim, ButtonTimelineReachesCia401Inputs) {
  crane_sim::SimScenario scenario = free_cart_scenario();
  // Presses at half periods so that no sample falls on an edge.
  scenario.buttons = {{true, 0.0105, 0.0205}, {false, 0.0305, 0.0405}, {true, 0.0355, 0.0505}};
  start(scenario);
  commission();
  for (int k = 1; k <= 60; ++k) {
    cycle(0, 0.0);
    const double t = k * kDt;  // the I/O module samples after the step of this SYNC
    const bool fwd = (t >= 0.0105 && t < 0.0205) || (t >= 0.0355 && t < 0.0505);
    const bool bwd = t >= 0.0305 && t < 0.0405;
    const drivers::ButtonState expected = drivers::combine_buttons(fwd, bwd);  // both = none
    ASSERT_EQ(master_->buttons(), expected) << "cycle " << k;
    ASSERT_EQ(master_->inputs().health(), drivers::InputHealth::kOk);
  }
  // External buttons on 0x203 (crane-sim's hand on the button): forward, then released.
  CanFrame press;
  press.id = 0x203;
  press.len = 1;
  press.data[0] = 0x01;
  ASSERT_EQ(master_ep_->send(press), drivers::SendResult::kSent);
  cycle(0, 0.0);
  EXPECT_EQ(master_->buttons(), (drivers::ButtonState{true, false}));
  press.data[0] = 0x00;
  ASSERT_EQ(master_ep_->send(press), drivers::SendResult::kSent);
  cycle(0, 0.0);
  EXPECT_EQ(master_->buttons(), (drivers::ButtonState{false, false}));
}

TEST_F(MasterMeetsCraneSim, SegmentedUploadOfTheDeviceName) {
  start(free_cart_scenario());
  co::SdoClient client(*master_ep_, 1, 200 * kMs);
  std::vector<std::uint8_t> name;
  const co::SdoResult r = co::sdo_upload(client, 0x1008, 0, name);
  ASSERT_TRUE(r.ok()) << co::describe(r);
  EXPECT_EQ(std::string(name.begin(), name.end()), "crane-sim CiA 402 drive");
  // The client's requests, CiA 301: initiate upload 0x40, then upload segment requests with the
  // toggle bit alternating, 0x60 0x70 0x60 0x70 (23 bytes = 7 + 7 + 7 + 2).
  std::vector<std::vector<std::uint8_t>> requests;
  for (const SeenFrame& s : frames_with_id(0x601)) requests.push_back(bytes(s.frame));
  ASSERT_EQ(requests.size(), 5u);
  EXPECT_EQ(requests[0], (std::vector<std::uint8_t>{0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(requests[1], (std::vector<std::uint8_t>{0x60, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(requests[2], (std::vector<std::uint8_t>{0x70, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(requests[3], (std::vector<std::uint8_t>{0x60, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(requests[4], (std::vector<std::uint8_t>{0x70, 0, 0, 0, 0, 0, 0, 0}));
}

TEST_F(MasterMeetsCraneSim, SilentNodeIsReportedByTheHeartbeatConsumerWithinItsTimeout) {
  crane_sim::SimScenario scenario = free_cart_scenario();
  crane_sim::FaultInjection silent;
  silent.at_s = 0.1;
  silent.device = crane_sim::SimDevice::kInclinometer;
  silent.kind = crane_sim::FaultKind::kSilent;
  scenario.faults = {silent};
  start(scenario);
  commission();
  const std::uint64_t timeout_ns = config_.node_heartbeat_timeout_ms * kMs;
  std::vector<co::HeartbeatEvent> timeouts;
  std::uint64_t reported_at = 0;
  for (int k = 1; k <= 600 && timeouts.empty(); ++k) {
    cycle(0, 0.0);
    timeouts = master_->check_heartbeats();
    reported_at = now_;
  }
  ASSERT_EQ(timeouts.size(), 1u);
  EXPECT_EQ(timeouts[0].node, 2);
  EXPECT_EQ(timeouts[0].kind, co::HeartbeatEventKind::kTimeout);
  // The last heartbeat of node 2 on the bus, as the observer saw it.
  const auto hb = frames_with_id(0x702);
  ASSERT_FALSE(hb.empty());
  const std::uint64_t last_hb = master_->heartbeats().status(2).last_heartbeat_ns;
  EXPECT_EQ(timeouts[0].time_ns, last_hb + timeout_ns);
  // Checked once per 1 ms cycle: reported in the first check after the deadline, not before.
  EXPECT_GT(reported_at, last_hb + timeout_ns);
  EXPECT_LE(reported_at, last_hb + timeout_ns + kMs);
  // The other two nodes kept their heartbeat (50 ms) and are not reported.
  EXPECT_FALSE(master_->heartbeats().status(1).timed_out);
  EXPECT_FALSE(master_->heartbeats().status(3).timed_out);
  // The consumer's last heartbeat of node 2 is the last 0x702 frame on the bus.
  EXPECT_EQ(hb.back().time_ns, last_hb);
}

TEST_F(MasterMeetsCraneSim, MasterHeartbeatStopsAndTheDriveFaultsByItselfWithEmcy) {
  start(free_cart_scenario());
  commission();
  ASSERT_GE(enable_drive(), 0);
  for (int k = 0; k < 100; ++k) cycle(cia402::controlword::kEnableOperation, 10.0);
  ASSERT_EQ(master_->drive().feedback().state, cia402::State::kOperationEnabled);
  ASSERT_TRUE(master_->emcys().empty());
  const auto master_hb = frames_with_id(0x77F);
  ASSERT_GE(master_hb.size(), 2u);  // 0x700 + 127, state byte 0x05 (operational)
  EXPECT_EQ(bytes(master_hb.back().frame), (std::vector<std::uint8_t>{0x05}));

  master_->set_heartbeat_enabled(false);  // the master "dies" but keeps listening
  const std::uint64_t last_master_hb = frames_with_id(0x77F).back().time_ns;
  std::uint64_t emcy_at = 0;
  for (int k = 0; k < 400 && master_->emcys().empty(); ++k) {
    cycle(cia402::controlword::kEnableOperation, 10.0);
    emcy_at = now_;
  }
  ASSERT_EQ(master_->emcys().size(), 1u);
  const co::Emcy& e = master_->emcys()[0];
  // CiA 301: 0x8130 "life guard error or heartbeat error", error register generic + communication.
  EXPECT_EQ(e.node, 1);
  EXPECT_EQ(e.error_code, 0x8130);
  EXPECT_EQ(e.error_register, 0x11);
  const auto emcy_frames = frames_with_id(0x081);
  ASSERT_EQ(emcy_frames.size(), 1u);
  EXPECT_EQ(bytes(emcy_frames[0].frame),
            (std::vector<std::uint8_t>{0x30, 0x81, 0x11, 0, 0, 0, 0, 0}));
  // The drive's consumer time is 200 ms from the master's last heartbeat.
  EXPECT_GE(emcy_at, last_master_hb + 200 * kMs);
  EXPECT_LE(emcy_at, last_master_hb + 201 * kMs);
  // The drive is in Fault (CiA 402: xxxx xxxx x0xx 1000 under mask 0x4F). After the loss it went
  // pre-operational (0x1029 = 0), so no TPDO: read the statusword by SDO.
  co::SdoClient client(*master_ep_, 1, 200 * kMs);
  std::uint16_t sw = 0;
  ASSERT_TRUE(co::sdo_upload_value(client, 0x6041, 0, sw).ok());
  EXPECT_EQ(cia402::decode_state(sw), cia402::State::kFault) << std::hex << sw;
  EXPECT_EQ(sw, 0x0218);  // fault + voltage enabled + remote
  EXPECT_EQ(sim_->drive().last_force_n(), 0.0);
}

}  // namespace
}  // namespace antisway
