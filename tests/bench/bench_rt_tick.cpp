// One 1 kHz tick without real I/O, two ways, because neither alone is the whole truth:
//
//  - BM_RtCycleTick: the daemon's own RtCycle::tick (daemon/core/rt_cycle.hpp) in Operation
//    enabled, on the in-process bus, with the daemon's LatestMailbox hand-over. An endpoint with
//    nothing attached would leave the supervisor waiting for the drive and time a tick that never
//    runs the controller, so a second endpoint plays the three nodes: before each tick it sends
//    their four TPDOs, after it drains RPDO1 + SYNC (+ heartbeat). The MPC thread is replaced by
//    handing back a precomputed plan for every 24th snapshot (no solve in the tick, as in the
//    daemon). The in-process bus takes a mutex per frame, so BM_InprocBusTraffic times exactly
//    that traffic with no cycle attached: the difference is the tick's own work.
//  - BM_ComposedTick: what the tick computes, composed by hand from the pure parts: estimator
//    predict + correct, scheme tick (MPC-PID on a plan), torque scaling and RPDO1 encode.
//    No supervisor, no device state machines, no bus.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>

#include "common/rt/latest_mailbox.hpp"
#include "control/controller_scheme.hpp"
#include "control/state_estimator.hpp"
#include "daemon/config/can_config.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/config/controller_config.hpp"
#include "daemon/core/rt_cycle.hpp"
#include "daemon/core/state_snapshot.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "drivers/canopen/pdo.hpp"

namespace {

using namespace antisway;
constexpr std::int64_t kMs = 1'000'000;
constexpr int kPeriodTicks = 24;

drivers::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  drivers::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

// The nodes' TPDOs after a SYNC: drive Operation enabled (0x1637) at rest, inclinometer level,
// forward button held (the supervisor operates only while a button is pressed). The cart never
// moves, so the velocity loop ends up at its force limit: the same arithmetic as any other tick.
struct NodeFrames {
  std::array<drivers::CanFrame, 4> tpdos{frame(0x181, {0x37, 0x16, 0, 0, 0, 0}),
                                         frame(0x281, {0, 0, 0, 0, 0, 0}), frame(0x182, {0, 0}),
                                         frame(0x183, {1})};
  void send(drivers::CanBus& nodes) const {
    for (const auto& f : tpdos) nodes.send(f);
  }
  static void drain(drivers::CanBus& nodes) {
    drivers::CanFrame f;
    while (nodes.receive(f)) {
    }
  }
};

// Keeps the first fault or stop request, so that a benchmark that left Operating can say why.
class FirstTroubleSink final : public core::EventSink {
 public:
  bool push(const core::CoreEvent& e) noexcept override {
    if (first_ == nullptr &&
        (e.kind == core::EventKind::kFault || e.kind == core::EventKind::kStopRequest ||
         e.kind == core::EventKind::kPlanExpired)) {
      first_ = e.reason;
      kind_ = core::to_string(e.kind);
    }
    return true;
  }
  std::string what() const {
    return first_ ? std::string(kind_) + ": " + first_ : std::string("no fault event");
  }

 private:
  const char* first_ = nullptr;
  const char* kind_ = "";
};

control::MpcPlan a_plan(const control::SchemeConfig& sc) {
  control::Mpc mpc(sc.mpc);
  control::MpcPlan plan;
  mpc.step(control::State(0.0, 0.2, 0.01, 0.0), 0.0, plan);
  return plan;
}

void BM_RtCycleTick(benchmark::State& state) {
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
  rt::LatestMailbox<core::StateSnapshot> snapshot_box;
  rt::LatestMailbox<core::PlanMessage> plan_box;
  core::MailboxSnapshotSink<rt::LatestMailbox<core::StateSnapshot>> snapshots(snapshot_box);
  core::MailboxPlanSource<rt::LatestMailbox<core::PlanMessage>> plans(plan_box);
  FirstTroubleSink events;
  core::Supervisor supervisor({}, &events);
  core::RtCycleConfig rc;
  rc.drive = config::drive_config(can);
  rc.inclinometer = config::inclinometer_config(can);
  rc.inputs = config::cia401_inputs_config(can);
  rc.inputs.debounce_samples = 1;
  rc.plan.model = cc.scheme.mpc.model;
  rc.plan.period_ticks = kPeriodTicks;
  core::RtCycle cycle(rc, *daemon, *scheme, estimator, supervisor, snapshots, plans, events);
  supervisor.begin_commissioning(0);
  supervisor.commissioning_finished(0, true, "ok");

  core::PlanMessage message;
  message.plan = a_plan(cc.scheme);
  message.status = control::SolveStatus::kOptimal;
  message.usable = true;
  NodeFrames node_frames;
  std::int64_t now_ns = 0;
  core::StateSnapshot snap;
  // Warm up into Operation enabled with a plan before timing. The button is seen released first
  // (presses count only after that), then held.
  for (int k = 0; k < 200; ++k) {
    node_frames.tpdos[3].data[0] = k < 20 ? 0 : 1;
    node_frames.send(*nodes);
    cycle.tick(now_ns += kMs);
    NodeFrames::drain(*nodes);
    if (snapshot_box.read(snap) && snap.tick % kPeriodTicks == 0) {
      message.first_tick = snap.tick;
      plan_box.write(message);
    }
  }
  // range(0): the PID periods each timed tick spans (1: on time; more: a late tick that catches
  // up the periods it missed, max_catch_up_periods 48 at most).
  const auto periods = static_cast<std::int64_t>(state.range(0));
  std::uint64_t next_due = (snap.tick / kPeriodTicks + 1) * kPeriodTicks;
  for (auto _ : state) {
    node_frames.send(*nodes);
    cycle.tick(now_ns += periods * kMs);
    NodeFrames::drain(*nodes);
    // The MPC thread's part, minus the solve: answer the first snapshot of each MPC period.
    if (snapshot_box.read(snap) && snap.tick >= next_due) {
      next_due = (snap.tick / kPeriodTicks + 1) * kPeriodTicks;
      message.first_tick = snap.tick;
      plan_box.write(message);
    }
  }
  if (supervisor.state() != core::SupervisorState::kOperating) {
    const std::string why = "the supervisor left Operating (" + events.what() +
                            "): the benchmark timed the wrong thing";
    state.SkipWithError(why.c_str());
  }
  state.counters["shifted_pct"] = 100.0 * static_cast<double>(cycle.counters().shifted_plan_ticks) /
                                  static_cast<double>(cycle.counters().ticks);
}
BENCHMARK(BM_RtCycleTick)->Arg(1)->Arg(4)->Arg(48);

// The bus traffic of BM_RtCycleTick alone: four frames in, three out (RPDO1, SYNC and on average
// less than one heartbeat; three is the upper bound), no cycle.
void BM_InprocBusTraffic(benchmark::State& state) {
  drivers::InprocBus bus;
  auto daemon = bus.attach("daemon");
  auto nodes = bus.attach("nodes");
  NodeFrames node_frames;
  const drivers::CanFrame rpdo = frame(0x201, {0x0F, 0, 0, 0});
  const drivers::CanFrame sync = frame(0x080, {});
  for (auto _ : state) {
    node_frames.send(*nodes);
    drivers::CanFrame f;
    while (daemon->receive(f)) {
    }
    daemon->send(rpdo);
    daemon->send(sync);
    NodeFrames::drain(*nodes);
  }
}
BENCHMARK(BM_InprocBusTraffic);

void BM_ComposedTick(benchmark::State& state) {
  const config::ControllerConfig cc = config::paper_controller_config();
  auto scheme = control::make_scheme(cc.scheme);
  scheme->reset(control::State::Zero());
  control::StateEstimator estimator(cc.estimator);
  estimator.reset(control::State::Zero());
  const control::MpcPlan plan = a_plan(cc.scheme);
  const drivers::canopen::PdoMapping rpdo{drivers::canopen::PdoEntry::u16(0x6040, 0),
                                          drivers::canopen::PdoEntry::i16(0x6071, 0)};
  constexpr double kPermillePerNewton = 1000.0 / 5000.0;  // illustrative torque scaling
  drivers::CanFrame out;
  std::array<std::int64_t, 2> values{0x000F, 0};
  double position_m = 0.0;
  double last_force_n = 0.0;
  int k = 0;
  for (auto _ : state) {
    position_m += 1e-6;  // measurements that change, so nothing is constant-folded
    estimator.predict(last_force_n);
    estimator.correct(position_m, 1e-3, 1e-4, true);
    const control::TickOutput o = scheme->tick(estimator.state(), 0.0, plan, k % kPeriodTicks);
    last_force_n = o.force_n;
    values[1] = std::lround(std::clamp(o.force_n * kPermillePerNewton, -32768.0, 32767.0));
    benchmark::DoNotOptimize(drivers::canopen::encode_pdo(rpdo, values, out));
    benchmark::DoNotOptimize(out);
    ++k;
  }
}
BENCHMARK(BM_ComposedTick);

}  // namespace
