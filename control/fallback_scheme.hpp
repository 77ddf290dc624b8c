// The degraded scheme: open-loop ZV-shaped anti-sway for when there is no usable sway
// measurement or MPC plan.
// Contract: m/s, m/s^2, N; a ControllerScheme (tick() on the RT thread, no allocation after
// construction, no I/O, threads or clocks); engage() and retune_rope() on the RT thread too.
#pragma once

#include "control/controller_scheme.hpp"
#include "control/pid.hpp"
#include "control/zv_shaper.hpp"

namespace antisway::control {

struct FallbackConfig {
  // Slope limit of the velocity reference before the shaper (m/s^2).
  double acceleration_mps2 = 1.5;
};

// Degraded open-loop anti-sway, for when there is no usable sway measurement (inclinometer
// silent, frozen or out of range) or no usable MPC plan: the operator reference w goes through a
// rate limiter (|dv/dt| <= acceleration_mps2), then the ZV shaper tuned on the model's pendulum
// mode (pendulum_mode.hpp), into the PID velocity loop with the schemes' Coulomb friction
// feedforward. The sway angle is never read.
//
// Why both: the ZV shaper convolved with any input cancels the sway mode of the linear pendulum
// whose cart follows the reference. The ramp keeps the velocity loop away from its force limit
// (a step of w would saturate it, the cart would then lag the shaped reference and the
// cancellation would be lost), so the plant stays near that linear behaviour. The reference is
// also clamped to the model's cart velocity limits.
//
// Like every scheme, tick() does not allocate (the shaper's delay line is sized at construction).
class FallbackScheme final : public ControllerScheme {
 public:
  // Throws std::invalid_argument naming the bad field (acceleration_mps2 <= 0 or non-finite, or
  // whatever the PID, the shaper or the pendulum mode reject in `scheme`).
  FallbackScheme(const SchemeConfig& scheme, const FallbackConfig& fb);

  SchemeKind kind() const override { return SchemeKind::kZvPid; }
  bool uses_mpc() const override { return false; }
  SolveStatus plan(const State& x, double reference_mps, MpcPlan& out) override;
  // A non-finite w is taken as 0 (stop). A non-finite state leaves the PID's previous output
  // (Pid::update's rule).
  TickOutput tick(const State& x, double reference_mps, const MpcPlan& plan, int substep) override;
  // Bumpless start with the drive at rest: limiter and shaper at 0.
  void reset(const State& x) override;

  // Bumpless take-over from another scheme in mid-motion: the limiter and the shaper start as if
  // `velocity_reference_mps` had been their input forever, and the first tick's force equals
  // `force_n` (as far as the PID's saturation allows; Pid::reset's current_output_n), whatever w
  // that tick brings. The PID is primed on that first tick, with that tick's measurement and
  // reference, so no derivative or proportional step appears. A non-finite
  // velocity_reference_mps (plain MPC has no velocity reference) takes the measured cart
  // velocity x[kCartVel] instead (0 if that is non-finite too); a non-finite force_n takes the
  // feedforward alone.
  void engage(const State& x, double velocity_reference_mps, double force_n);

  const FallbackConfig& fallback_config() const { return fallback_; }
  const ZvShaper& shaper() const { return shaper_; }
  // The shaper for the rope found from the swing (RopeLengthEstimator), restarted at the
  // limiter's output: call it only while the fallback is not driving. No allocation; false (and
  // nothing changed) for a rope beyond 4x the configured one or not positive.
  bool retune_rope(double rope_length_m);
  // The shaper on the rope a hoist measures, followed without a restart while it moves
  // (control::follow_rope); false as there for a bad rope or one beyond the shaper's room.
  bool follow_rope(double rope_length_m);
  double rope_length_m() const { return rope_length_m_; }  // the shaper's rope
  // The rate limiter's output of the last tick (the shaper's input).
  double limited_reference_mps() const { return limited_mps_; }

 private:
  SchemeConfig config_;
  FallbackConfig fallback_;
  double max_step_mps_;  // acceleration_mps2 * PID period
  Pid pid_;
  ZvShaper shaper_;
  double limited_mps_ = 0.0;
  double rope_length_m_;
  bool prime_pid_ = false;  // engage() pending: prime the PID on the next tick
  double engage_force_n_ = 0.0;
};

}  // namespace antisway::control
