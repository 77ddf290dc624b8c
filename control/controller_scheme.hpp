// The controller schemes (mpc, mpc-pid, zv-pid, pid, antisway) behind one interface, split the
// way the daemon runs them: plan() per MPC period, tick() per PID period.
// Contract: SI units (N, m/s, s, rad); make_scheme() allocates; tick() (RT thread) never does;
// plan() and after_plan() (MPC thread) only where a scheme says so (antisway's new rope, Ipopt
// offline); each side keeps its own state; no I/O, threads or clocks (time counts ticks).
#pragma once

#include <memory>
#include <optional>
#include <string_view>

#include "control/antisway_config.hpp"
#include "control/crane_model.hpp"
#include "control/mpc.hpp"
#include "control/pid.hpp"

namespace antisway::control {

enum class SchemeKind {
  kMpc,       // standard MPC: u_bar_1 straight to the drive as a force, held for the MPC period
  kMpcPid,    // the paper: MPC-predicted cart velocity -> stiff PID, u_bar_1 as feedforward
  kZvPid,     // ZV-shaped operator reference -> PID velocity loop (industrial open-loop anti-sway)
  kPid,       // operator reference -> PID velocity loop, no anti-sway
  kAntisway,  // MPC-PID + the unmodelled force cancelled, a swing-weighed stop, hold at rest
};

inline constexpr std::string_view kSchemeNames[] = {"mpc", "mpc-pid", "zv-pid", "pid", "antisway"};
std::string_view to_string(SchemeKind kind);
bool scheme_from_string(std::string_view name, SchemeKind& kind);

// How MPC-PID turns a plan into the PID's velocity reference.
enum class VelocityReference {
  kPerPeriod,   // the paper: the cart velocity predicted at k+1, renewed once per MPC period
  kPerSubstep,  // the model's predicted cart velocity at every PID sub-step under u_bar_1
};

struct SchemeConfig {
  SchemeKind kind = SchemeKind::kMpcPid;
  MpcConfig mpc;
  PidConfig pid;
  VelocityReference velocity_reference = VelocityReference::kPerPeriod;
  // Coulomb friction the velocity loop adds as feedforward in the direction of its reference
  // (0: none, as in the paper). The sign is smoothed over +-friction_feedforward_band_mps.
  double friction_feedforward_n = 0.0;
  double friction_feedforward_band_mps = 0.01;
  AntiswayConfig antisway;  // used by kAntisway only
  // With a hoist, the longest rope it can pay out (its lower soft limit): the ZV shapers' delay
  // lines have room for its pendulum. 0: no hoist (room for kShaperRopeRoomFactor times the
  // model's rope, for a rope found from the swing).
  double longest_rope_m = 0.0;
};

// What the 1 kHz part of a scheme produces each PID period.
struct TickOutput {
  double force_n = 0.0;     // total force command (feedforward + feedback), saturated
  double force_ff_n = 0.0;  // the MPC feedforward part (u_bar_1), 0 without MPC
  // The velocity loop's setpoint (NaN when there is none).
  double cart_velocity_reference_mps = 0.0;
};

// A controller scheme split the way the daemon runs it: plan() every MPC period (MPC thread),
// tick() every PID period (RT thread) with the newest plan. Offline, both are called in sequence.
// Neither allocates after construction (Ipopt, when selected, allocates inside its own solve).
class ControllerScheme {
 public:
  virtual ~ControllerScheme() = default;
  virtual SchemeKind kind() const = 0;
  virtual bool uses_mpc() const = 0;
  // MPC thread: a new plan from the state at the start of the MPC period.
  virtual SolveStatus plan(const State& x, double reference_mps, MpcPlan& out) = 0;
  // RT thread: one PID period. `plan` is the newest plan and `substep` the number of PID periods
  // since the state it was computed from (0 on the tick that starts the MPC period).
  virtual TickOutput tick(const State& x, double reference_mps, const MpcPlan& plan,
                          int substep) = 0;
  // Bumpless (re)start from the measured state with the drive at rest.
  virtual void reset(const State& x) = 0;
  // The RT thread's part only (PID, shaper), from the measured state at rest, while the MPC
  // thread may be planning: used when the loop starts driving again after a fault reset.
  virtual void reset_loop(const State& x) { reset(x); }
  // The estimator's unmodelled force on the cart (N, entering like the drive force). Only schemes
  // that use it (antisway) keep it; the others ignore it, so their output does not change.
  // Call the first on the thread that calls plan(), just before plan(), and the second on the
  // thread that calls tick(), just before tick(): each side keeps its own copy, no sharing.
  virtual void observe_disturbance_for_plan(double /*force_disturbance_n*/) {}
  virtual void observe_disturbance_for_tick(double /*force_disturbance_n*/) {}
  // The rope length, on the thread that calls plan(), just before plan(): the hoist's measured
  // one, or without a hoist the one estimated from the swing (RopeLengthEstimator; the configured
  // rope until it has one). Only antisway uses it.
  virtual void observe_rope_length_for_plan(double /*length_m*/) {}
  // The rope's speed the hoist measures (m/s, > 0 pays out), with the length above; only with a
  // hoist. antisway's plans take it into their model (HoistingMpc: l' and the Coriolis term).
  virtual void observe_rope_speed_for_plan(double /*speed_mps*/) {}
  // The rope length the hoist measures, on the thread that calls tick(), just before tick(); only
  // with a hoist (without one every scheme keeps the configured rope). zv-pid's shaper and
  // antisway's at-rest rule follow it; the others ignore it.
  virtual void observe_rope_length_for_tick(double /*length_m*/) {}
  // RT thread, after tick(): the scheme's own at-rest rule, for the daemon's supervisor (the
  // operator's release and the controlled stop end on it). true once the scheme holds the crane
  // because cart and load are still; std::nullopt when the scheme has no such rule (the
  // supervisor then applies its own sway-amplitude limit). Only antisway has one.
  virtual std::optional<bool> at_rest() const { return std::nullopt; }
  // MPC thread, after the plan is handed over: work with no deadline of its own (antisway
  // condenses again, one at a time, the plans a rope update has made stale). Nothing by default.
  virtual void after_plan() {}
};

// Coulomb friction compensation in the direction the velocity loop is asked to move, linear
// inside +-friction_feedforward_band_mps so that a reference near zero does not chatter between
// +F and -F (every scheme with a velocity loop adds it).
double friction_feedforward(const SchemeConfig& config, double v_ref);

// Throws std::invalid_argument with the reason when the configuration is inconsistent.
std::unique_ptr<ControllerScheme> make_scheme(const SchemeConfig& config);

}  // namespace antisway::control
