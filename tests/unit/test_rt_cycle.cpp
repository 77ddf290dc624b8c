// RtCycle on the in-process bus with the test playing the three nodes frame by frame: the tick
// makes no heap allocation (daemon/rt/alloc_counter hooks), sends RPDO1 before SYNC every tick,
// and its RPDO1 follows the CiA 402 CST mapping (controlword u16 + target torque i16).
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "alloc_counter_hooks.cpp"  // test-only allocator hooks, once per executable
#include "control/controller_scheme.hpp"
#include "control/state_estimator.hpp"
#include "daemon/config/can_config.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/config/controller_config.hpp"
#include "daemon/core/inline_mpc.hpp"
#include "daemon/core/mpc_stage.hpp"
#include "daemon/core/rt_cycle.hpp"
#include "daemon/rt/alloc_counter.hpp"
#include "daemon/rt/spsc_queue.hpp"
#include "drivers/can/inproc_bus.hpp"

namespace antisway::core {
namespace {

constexpr std::int64_t kMs = 1'000'000;

drivers::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  drivers::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

TEST(RtCycle, TickAllocatesNothingAndSendsRpdoThenSync) {
  if (rt::alloc_counter::coverage() == rt::alloc_counter::Coverage::kNone) GTEST_SKIP();
  config::CanConfig can;
  can.drive.rated_torque_from_device = false;
  can.drive.scaling.rated_torque_mnm = 5000;
  can.inclinometer.resolution_mdeg = 10;
  const config::ControllerConfig cc = config::paper_controller_config();

  drivers::InprocBus bus;
  auto daemon = bus.attach("daemon");
  auto nodes = bus.attach("nodes");
  auto scheme = control::make_scheme(cc.scheme);
  scheme->reset(control::State::Zero());
  control::StateEstimator estimator(cc.estimator);
  MpcStage stage(*scheme);
  InlineMpc mpc(stage, 24);
  rt::SpscQueue<CoreEvent, 256> queue;
  QueueEventSink<rt::SpscQueue<CoreEvent, 256>> events(queue);
  Supervisor supervisor({}, &events);
  RtCycleConfig rc;
  rc.drive = config::drive_config(can);
  rc.inclinometer = config::inclinometer_config(can);
  rc.inputs = config::cia401_inputs_config(can);
  rc.inputs.debounce_samples = 1;
  rc.plan.model = cc.scheme.mpc.model;
  RtCycle cycle(rc, *daemon, *scheme, estimator, supervisor, mpc, mpc, events);
  supervisor.begin_commissioning(0);
  supervisor.commissioning_finished(0, true, "ok");

  std::uint64_t allocations = 0;
  int rpdo_then_sync = 0;
  for (int k = 0; k < 3000; ++k) {
    // The nodes' TPDOs of the last SYNC: Operation enabled (0x1637), at rest, forward button.
    nodes->send(frame(0x181, {0x37, 0x16, 0, 0, 0, 0}));
    nodes->send(frame(0x281, {0, 0, 0, 0, 0, 0}));
    nodes->send(frame(0x182, {0, 0}));
    nodes->send(frame(0x183, {k > 100 ? std::uint8_t{1} : std::uint8_t{0}}));
    {
      rt::alloc_counter::Scope scope;
      cycle.tick((k + 1) * kMs);
      allocations += scope.allocations();
    }
    drivers::CanFrame a, b;
    ASSERT_TRUE(nodes->receive(a));
    ASSERT_TRUE(nodes->receive(b));
    if (a.id == 0x201 && a.len == 4 && b.id == 0x080 && b.len == 0) ++rpdo_then_sync;
    while (nodes->receive(a)) {
    }  // master heartbeat
    CoreEvent e;
    while (queue.pop(e)) {
    }
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(rpdo_then_sync, 3000);
  EXPECT_EQ(supervisor.state(), SupervisorState::kOperating);
  // The forward button (bit 0 of 0x6000:01) gives the reference +alpha (6).
  EXPECT_DOUBLE_EQ(cycle.output().reference_mps, cc.reference_speed_mps);
  EXPECT_EQ(cycle.output().controlword, drivers::cia402::controlword::kEnableOperation);
}

}  // namespace
}  // namespace antisway::core
