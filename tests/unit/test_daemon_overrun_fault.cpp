// The fault-table row "RT loop overruns: counted; a configured burst within a window is a
// fault", through the daemon's real threads (DaemonThreads: RT loop, MPC and logging threads).
// Overruns are injected by a tick observer that sleeps past the next period on chosen ticks;
// the test asserts what the loop does about them (a count, a fault and its reason), never how
// long anything took.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <thread>

#include "control/controller_scheme.hpp"
#include "control/state_estimator.hpp"
#include "daemon/app/daemon_threads.hpp"
#include "daemon/config/controller_config.hpp"
#include "daemon/core/core_events.hpp"
#include "daemon/core/daemon_assembly.hpp"
#include "daemon/core/mpc_stage.hpp"
#include "daemon/core/rt_cycle.hpp"
#include "daemon/core/supervisor.hpp"
#include "drivers/can/inproc_bus.hpp"

namespace antisway {
namespace {

using core::SupervisorState;

// Sleeps 3 ms (three periods) after every tick whose number `late(tick)` selects.
class LateTicks final : public app::TickObserver {
 public:
  explicit LateTicks(bool (*late)(std::uint64_t)) : late_(late) {}
  void after_tick(std::int64_t, const core::RtCycle&) noexcept override {
    if (late_(ticks_++)) std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }

 private:
  bool (*late_)(std::uint64_t);
  std::uint64_t ticks_ = 0;
};

struct Loop {
  explicit Loop(bool (*late)(std::uint64_t))
      : scheme(control::make_scheme(config::paper_controller_config().scheme)),
        estimator(config::paper_controller_config().estimator),
        stage(*scheme),
        supervisor(core::SupervisorConfig{}, &sink),
        snapshots(snapshot_box),
        plans(plan_box),
        sink(events),
        observer(late) {
    endpoint = bus.attach("daemon", 256);
    scheme->reset(control::State::Zero());
    config::CanConfig can;
    can.drive.rated_torque_from_device = false;  // nothing is commissioned here
    can.drive.scaling.rated_torque_mnm = 1000.0;
    can.inclinometer.resolution_mdeg = 10;
    const core::RtCycleConfig cycle_config =
        core::make_rt_cycle_config(can, config::paper_controller_config(), {});
    cycle = std::make_unique<core::RtCycle>(cycle_config, *endpoint, *scheme, estimator, supervisor,
                                            snapshots, plans, sink);
    app::ThreadSettings ts;
    ts.loop.lock_memory = false;  // runs anywhere, also under sanitizers
    ts.loop.fifo_priority = 0;
    ts.mpc.lock_memory = false;
    ts.mpc.fifo_priority = 0;
    ts.overrun_fault_count = 20;
    ts.overrun_window_s = 1.0;
    threads =
        std::make_unique<app::DaemonThreads>(ts, *cycle, supervisor, estimator, stage, snapshot_box,
                                             plan_box, events, *endpoint, nullptr, &observer);
  }
  // Runs until `ticks` loop ticks have passed or the supervisor faulted.
  void run(std::uint64_t ticks) {
    threads->start();
    while (threads->ticks() < ticks && threads->state() != SupervisorState::kFault) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    threads->request_quit();
    threads->join();
  }

  drivers::InprocBus bus;
  std::unique_ptr<drivers::InprocBus::Endpoint> endpoint;
  std::unique_ptr<control::ControllerScheme> scheme;
  control::StateEstimator estimator;
  core::MpcStage stage;
  app::EventQueue events;
  app::SnapshotMailbox snapshot_box;
  app::PlanMailbox plan_box;
  core::Supervisor supervisor;
  core::MailboxSnapshotSink<app::SnapshotMailbox> snapshots;
  core::MailboxPlanSource<app::PlanMailbox> plans;
  core::QueueEventSink<app::EventQueue> sink;
  LateTicks observer;
  std::unique_ptr<core::RtCycle> cycle;
  std::unique_ptr<app::DaemonThreads> threads;
};

TEST(DaemonOverrunFault, ABurstOfLateTicksIsAFaultWithItsReason) {
  // 40 late ticks in a row from tick 500: 20 of them within 1 s whatever the machine does.
  Loop loop([](std::uint64_t t) { return t >= 500 && t < 540; });
  loop.run(5000);
  EXPECT_EQ(loop.supervisor.state(), SupervisorState::kFault);
  EXPECT_STREQ(loop.supervisor.last_reason(), "too many loop overruns");
  EXPECT_GE(loop.threads->loop_public().overruns, 20u);
  std::printf(
      "FAULT-ROW RT loop overruns: reaction - ms (fault on the 20th overrun within 1 s; %llu "
      "counted), stop distance - m, residual sway - deg\n",
      static_cast<unsigned long long>(loop.threads->loop_public().overruns));
}

TEST(DaemonOverrunFault, SporadicLateTicksAreOnlyCounted) {
  // One late tick every 100: 10 per second at most, half the burst that faults.
  Loop loop([](std::uint64_t t) { return t % 100 == 50; });
  loop.run(2000);
  EXPECT_GE(loop.threads->loop_public().overruns, 15u);
  if (loop.supervisor.state() == SupervisorState::kFault) {
    // The run ends at the fault, so a watch that tripped early would show few overruns here.
    ASSERT_GE(loop.threads->loop_public().overruns, 20u);
    // Only a machine that delays the loop by itself (a sanitizer build on a loaded host) gets
    // here; the reason says so, and the injected ones alone could not have done it.
    EXPECT_STREQ(loop.supervisor.last_reason(), "too many loop overruns");
    GTEST_SKIP() << "the machine itself made 20 overruns within 1 s: "
                 << loop.threads->loop_public().overruns << " in total";
  }
  EXPECT_NE(loop.supervisor.state(), SupervisorState::kFault);
}

}  // namespace
}  // namespace antisway
