#include "tools/crane_sim/lockstep_harness.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/rt/spsc_queue.hpp"
#include "control/state_estimator.hpp"
#include "daemon/config/can_plans.hpp"
#include "daemon/core/daemon_assembly.hpp"
#include "daemon/core/inline_mpc.hpp"
#include "daemon/core/mpc_stage.hpp"
#include "drivers/can/inproc_bus.hpp"
#include "tools/crane_sim/crane_sim.hpp"

namespace antisway::crane_sim {

namespace {

constexpr std::int64_t kMs = 1'000'000;

core::RtCycleConfig rt_config(const LockstepOptions& o,
                              const std::vector<drivers::CommissioningReport>& reports) {
  core::RtCycleConfig c = core::make_rt_cycle_config(o.can, o.controller, reports, o.state_source,
                                                     o.safety.max_plan_age_periods);
  core::apply_safety(o.safety, c);
  return c;
}

// The inline MPC's plans held back by LockstepOptions::plan_delay_periods, as a stalled MPC
// thread delivers them: each reaches the loop at its own time; when several are due at once the
// loop gets the newest (the thread's mailbox keeps only that). The loop's period count is the
// newest snapshot's.
class HeldBackPlans final : public core::PlanSource {
 public:
  HeldBackPlans(core::InlineMpc& mpc, std::function<int(std::uint64_t)> delay)
      : mpc_(mpc), delay_(std::move(delay)) {}
  bool take(core::PlanMessage& out) noexcept override {
    if (!delay_) return mpc_.take(out);
    if (mpc_.take(in_)) {
      const auto delay = static_cast<std::uint64_t>(std::max(0, delay_(in_.first_tick)));
      held_.push_back({in_.first_tick + delay, in_});
    }
    const std::uint64_t now = mpc_.last_snapshot().tick;
    bool any = false;
    while (!held_.empty() && held_.front().release_tick <= now) {
      out = held_.front().plan;
      held_.pop_front();
      any = true;
    }
    return any;
  }

 private:
  struct Held {
    std::uint64_t release_tick;
    core::PlanMessage plan;
  };
  core::InlineMpc& mpc_;
  std::function<int(std::uint64_t)> delay_;
  core::PlanMessage in_{};
  std::deque<Held> held_;  // in the order solved (a constant delay keeps them in release order)
};

// The daemon's side of the bus with some of crane-sim's answers held back for one tick
// (LockstepOptions::answers_in_time).
class LateAnswerBus final : public drivers::CanBus {
 public:
  using Lose = std::function<bool(const drivers::CanFrame&)>;
  LateAnswerBus(drivers::CanBus& bus, Lose lose, Lose hold = nullptr)
      : bus_(bus), lose_(std::move(lose)), hold_(std::move(hold)) {}
  drivers::SendResult send(const drivers::CanFrame& frame) override { return bus_.send(frame); }
  bool receive(drivers::CanFrame& frame) override {
    if (released_ < held_.size()) {
      frame = held_[released_++];
      return true;
    }
    return !holding_ && pull(frame);
  }
  drivers::BusState state() const override { return bus_.state(); }
  drivers::BusCounters counters() const override { return bus_.counters(); }
  drivers::RecoveryResult recover() override { return bus_.recover(); }

  // Before a tick: the first `in_time` of the waiting frames are read by it, the rest only by the
  // next tick.
  void before_tick(int in_time) {
    held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(released_));
    released_ = 0;
    holding_ = false;
    if (in_time < 0 && !hold_) return;
    std::vector<drivers::CanFrame> waiting;
    drivers::CanFrame f;
    while (pull(f)) waiting.push_back(f);
    late_.clear();
    int seen = 0;
    for (const drivers::CanFrame& w : waiting) {
      if (hold_ && hold_(w)) {
        late_.push_back(w);
      } else if (in_time < 0 || seen++ < in_time) {
        held_.push_back(w);
      } else {
        late_.push_back(w);
      }
    }
    holding_ = true;
  }
  // After the tick: the late frames come first for the next one.
  void after_tick() {
    if (!holding_) return;
    held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(released_));
    released_ = 0;
    held_.insert(held_.end(), late_.begin(), late_.end());
    late_.clear();
    holding_ = false;
  }

 private:
  bool pull(drivers::CanFrame& frame) {
    while (bus_.receive(frame)) {
      if (!lose_ || !lose_(frame)) return true;
    }
    return false;
  }

  drivers::CanBus& bus_;
  Lose lose_, hold_;
  std::vector<drivers::CanFrame> held_, late_;
  std::size_t released_ = 0;
  bool holding_ = false;
};

}  // namespace

double LockstepResult::sim_time_at(std::int64_t ns) const {
  if (sim_time_per_tick.empty() || ns < tick0_ns) return 0.0;
  // The last tick that ran at or before `ns`.
  const auto after = std::upper_bound(daemon_time_per_tick.begin(), daemon_time_per_tick.end(), ns);
  const auto k = static_cast<std::size_t>(
      std::max<std::ptrdiff_t>(0, std::distance(daemon_time_per_tick.begin(), after) - 1));
  return sim_time_per_tick[std::min(k, sim_time_per_tick.size() - 1)];
}

LockstepResult run_lockstep(const LockstepOptions& o) {
  LockstepResult result;
  if (!(std::abs(o.sim.period_s - o.controller.scheme.pid.period_s) < 1e-12) ||
      !(std::abs(o.can.sync_period_s - o.controller.scheme.pid.period_s) < 1e-12)) {
    throw std::invalid_argument(
        "lockstep needs crane-sim's period, the SYNC period and the PID period to be equal");
  }

  const std::int64_t period_ns = std::llround(o.controller.scheme.pid.period_s * 1e9);
  result.tick_period_ns = period_ns;
  drivers::InprocBus bus;
  auto daemon_ep = bus.attach("daemon", 1 << 14);
  auto sim_ep = bus.attach("crane-sim", 1 << 14);
  CraneSim sim(*sim_ep, o.sim, Stepping::kLockstep);
  if (o.on_frame) {
    bus.set_observer([&](const drivers::CanFrame& f, const std::string& sender) {
      o.on_frame(f, sender, sim.time_s());
    });
  }

  rt::SpscQueue<core::CoreEvent, 4096> queue;
  core::QueueEventSink<rt::SpscQueue<core::CoreEvent, 4096>> events(queue);
  auto drain = [&] {
    queue.drain([&](const core::CoreEvent& e) {
      core::CoreEvent kept = e;
      kept.reason = result.reason_texts->emplace_back(e.reason ? e.reason : "").c_str();
      result.events.push_back(kept);
    });
  };
  core::SupervisorConfig supervisor_config = o.supervisor;
  const control::CraneParams& model = o.controller.scheme.mpc.model;
  supervisor_config.pendulum_omega_rad_s = std::sqrt(model.gravity_mps2 / model.rope_length_m);
  core::Supervisor supervisor(supervisor_config, &events);

  // Start-up: power on, then SDO commissioning of every node, crane-sim answering in between.
  std::int64_t now_ns = 1000 * kMs;
  // Frames carry the time they were sent, as the kernel's receive stamps do on SocketCAN: a late
  // tick drains answers that are periods old, and judges them by that.
  bus.set_clock([&] { return static_cast<std::uint64_t>(now_ns); });
  sim.power_on(static_cast<std::uint64_t>(now_ns));
  if (o.before_commissioning) o.before_commissioning(sim);
  supervisor.begin_commissioning(now_ns);
  drivers::CommissioningOptions options = config::commissioning_options(o.can);
  options.sdo.idle = [&] { sim.poll(static_cast<std::uint64_t>(now_ns)); };
  options.sdo.other_frames = [](const drivers::CanFrame&) {};  // boot-ups: the plan resets them
  const char* failure = nullptr;
  for (const drivers::NodeCommissioning& plan : config::commissioning_plans(o.can)) {
    result.reports.push_back(drivers::commission_node(*daemon_ep, plan, options));
    if (!result.reports.back().ok) {
      failure = "SDO commissioning failed";
      break;
    }
  }
  result.commissioned = failure == nullptr;
  supervisor.commissioning_finished(now_ns, result.commissioned,
                                    failure ? failure : "all nodes commissioned");
  drain();
  if (!result.commissioned) {
    result.final_state = supervisor.state();
    return result;
  }

  // The daemon's objects, as antiswayd builds them after commissioning.
  // With a hoist, its longest rope as load_daemon_config gives it (config::use_hoist_rope).
  config::ControllerConfig controller = o.controller;
  if (o.can.hoist) config::use_hoist_rope(controller, o.can.hoist->rope_length_max_m);
  control::SchemeConfig scheme_config = controller.scheme;
  scheme_config.kind = o.scheme;
  std::unique_ptr<control::ControllerScheme> scheme = control::make_scheme(scheme_config);
  if (o.wrap_scheme) scheme = o.wrap_scheme(std::move(scheme));
  scheme->reset(control::State::Zero());  // before the loop starts (the crane hangs at rest)
  control::StateEstimator estimator(controller.estimator);
  core::MpcStage stage(*scheme);
  const core::RtCycleConfig cycle_config = rt_config(o, result.reports);
  core::InlineMpc mpc(stage, cycle_config.plan.period_ticks);
  std::uint64_t loop_tick = 0;  // hooks.tick, for the bus wrapper built before the hooks
  LateAnswerBus::Lose lose;
  if (o.lose_answer) {
    lose = [&](const drivers::CanFrame& f) { return o.lose_answer(f, loop_tick); };
  }
  LateAnswerBus::Lose hold;
  if (o.hold_answer) {
    hold = [&](const drivers::CanFrame& f) { return o.hold_answer(f, loop_tick); };
  }
  LateAnswerBus daemon_bus(*daemon_ep, std::move(lose), std::move(hold));
  const core::EstimatorRetuning retuning =
      core::make_estimator_retuning(scheme_config, controller.estimator, estimator,
                                    /*measured_rope=*/o.can.hoist.has_value());
  HeldBackPlans plans(mpc, o.plan_delay_periods);
  core::RtCycle cycle(cycle_config, daemon_bus, *scheme, estimator, supervisor, mpc, plans, events,
                      o.external_buttons);
  stage.set_retuner(retuning.retuner.get());
  cycle.set_estimator_handover(retuning.handover.get());
  std::unique_ptr<control::FallbackScheme> fallback;
  if (o.fallback) {
    config::ControllerConfig fallback_controller = o.controller;
    fallback_controller.scheme = scheme_config;
    fallback = core::make_fallback(fallback_controller, o.safety);
    cycle.set_fallback(fallback.get());
  }
  LockstepHooks hooks{cycle, supervisor, bus, *daemon_ep, sim};

  const long steps = std::lround(o.duration_s / o.sim.period_s);
  result.trace.reserve(static_cast<std::size_t>(steps));
  bool stop_sent = false;
  result.tick0_ns = now_ns + period_ns;
  result.sim_time_per_tick.reserve(static_cast<std::size_t>(steps) + 1000);
  result.daemon_time_per_tick.reserve(static_cast<std::size_t>(steps) + 1000);
  const auto max_ticks = static_cast<std::uint64_t>(steps) +
                         static_cast<std::uint64_t>(std::llround(o.max_loop_s / o.sim.period_s));
  // A late tick's periods run as crane-sim's free run (from half a period without SYNC, which an
  // on-time loop never leaves).
  if (o.late_periods) sim.set_free_run_after_ns(static_cast<std::uint64_t>(period_ns / 2));
  while (static_cast<long>(sim.counters().steps) < steps && hooks.tick < max_ticks) {
    now_ns += period_ns;
    if (const int late = o.late_periods ? o.late_periods(hooks.tick + 1) : 0; late > 0) {
      now_ns += late * period_ns;
      sim.poll(static_cast<std::uint64_t>(now_ns - period_ns / 2));  // the stalled periods
      result.peak_cart_speed_mps =
          std::max(result.peak_cart_speed_mps, std::abs(sim.plant_state().cart_vel_mps));
    }
    const double t = sim.time_s();
    const sim::PlantState truth = sim.plant_state();
    const double payload_vel = sim.payload_velocity_mps();
    if (o.stop_at_s && !stop_sent && t >= *o.stop_at_s) {
      cycle.request_stop();
      stop_sent = true;
    }
    result.sim_time_per_tick.push_back(t);
    result.daemon_time_per_tick.push_back(now_ns);
    result.peak_cart_speed_mps = std::max(result.peak_cart_speed_mps, std::abs(truth.cart_vel_mps));
    hooks.now_ns = now_ns;
    if (o.before_tick) o.before_tick(t, hooks);
    ++hooks.tick;
    const std::uint64_t syncs_before = sim.counters().syncs;
    loop_tick = hooks.tick;
    daemon_bus.before_tick(o.answers_in_time ? o.answers_in_time(hooks.tick) : -1);
    cycle.tick(now_ns);
    daemon_bus.after_tick();
    sim.poll(static_cast<std::uint64_t>(now_ns));  // RPDO1 committed, physics step, TPDOs
    drain();
    if (!result.ready_at_s && supervisor.state() == core::SupervisorState::kReady) {
      result.ready_at_s = t;
    }
    if (sim.counters().syncs == syncs_before) continue;  // no SYNC: no physics step
    const core::RtCycleOutput& out = cycle.output();
    ctl::TraceRow row;
    row.t_s = t;
    row.w_mps = out.reference_mps;
    row.payload_vel_mps = payload_vel;
    row.cart_pos_m = truth.cart_pos_m;
    row.cart_vel_mps = truth.cart_vel_mps;
    row.theta_rad = truth.theta_rad;
    row.theta_dot_radps = truth.theta_dot_rad_s;
    row.force_N = sim.drive().last_force_n();  // what the drive applied for this step
    row.force_ff_N = out.force_ff_n;
    row.disturbance_N = o.sim.disturbance_n(t);
    result.trace.push_back(row);
  }
  result.final_state = supervisor.state();
  result.final_statusword = cycle.drive().feedback().statusword;
  result.counters = cycle.counters();
  result.health = cycle.health();
  result.mpc_solves = stage.solves();
  result.mpc_failures = stage.failures();
  return result;
}

}  // namespace antisway::crane_sim
