#include "daemon/core/jog_session.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace antisway::core {

namespace {

constexpr double kNsPerS = 1e9;
// The expected swing is integrated in steps no longer than this (the loop's tick, or a late one
// cut into pieces), semi-implicit Euler: stable and within 0.1 % of the closed form at 1 ms.
constexpr double kModelStepS = 0.001;
// How far beyond the jog the cart may get before the drive quick-stops: twice its speed or
// distance, and this much more (measurement noise, the ramp of a slow drive).
constexpr double kGuardSpeedMarginMps = 0.05;
constexpr double kGuardDistanceMarginM = 0.05;
// Torque mode: the path's error becomes speed over this time; the jog gives it this long after
// the profile, and takes this much left as done.
constexpr double kPathTimeConstantS = 0.3;
constexpr double kPathTimeoutS = 3.0;
constexpr double kPathToleranceM = 0.001;

double seconds_between(std::int64_t from_ns, std::int64_t to_ns) {
  return static_cast<double>(to_ns - from_ns) / kNsPerS;
}

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("jog: ") + what);
}

}  // namespace

JogSession::JogSession(const JogConfig& config) : config_(config), speed_loop_(config.speed_loop) {
  require(config.accel_mps2 > 0.0 && std::isfinite(config.accel_mps2), "accel_mps2 must be > 0");
  require(config.max_speed_mps > 0.0 && config.max_distance_m > 0.0,
          "max_speed_mps and max_distance_m must be > 0");
  require(config.cart_velocity_limit_mps > 0.0, "cart_velocity_limit_mps must be > 0");
  require(config.rope_length_m > 0.0 && config.gravity_mps2 > 0.0,
          "rope_length_m and gravity_mps2 must be > 0");
  require(config.moving_mass_kg > 0.0, "moving_mass_kg must be > 0");
  require(config.at_rest_velocity_mps > 0.0 && config.settle_hold_s > 0.0 &&
              config.settle_timeout_s > config.settle_hold_s,
          "at_rest_velocity_mps, settle_hold_s must be > 0, settle_timeout_s > settle_hold_s");
}

const char* JogSession::refusal(const JogRequest& request, const JogMeasurement& at) const {
  const double speed = std::abs(request.speed_mps);
  if (!(speed > 0.0) || !std::isfinite(speed) ||
      speed > std::min(config_.max_speed_mps, config_.cart_velocity_limit_mps)) {
    return "jog speed must be above 0 and at most the jog's limit and the cart's velocity limit";
  }
  if (!(request.distance_m > 0.0) || request.distance_m > config_.max_distance_m) {
    return "jog distance must be above 0 and at most the jog's limit";
  }
  if (active()) return "a jog is running";
  const control::JogProfile profile(speed, request.distance_m, config_.accel_mps2);
  const double omega = std::sqrt(config_.gravity_mps2 / config_.rope_length_m);
  const double expected = profile.sway_amplitude_after_ramp_rad(omega, config_.gravity_mps2);
  if (expected < config_.min_expected_sway_rad) {
    return "the jog is too gentle to show the sway's sign: jog faster";
  }
  const double initial = std::hypot(at.theta_rad, at.theta_dot_rad_s / omega);
  if (initial > config_.max_initial_sway_fraction * expected) {
    return "the payload swings too much to see the jog's own swing: wait until it hangs still";
  }
  return nullptr;
}

void JogSession::refuse(const JogRequest& request, const char* reason) {
  report_ = JogReport{};
  report_.id = request.id;
  report_.phase = JogPhase::kRefused;
  report_.reason = reason;
  report_.speed_mps = request.speed_mps;
  report_.distance_m = request.distance_m;
}

void JogSession::start(const JogRequest& request, const JogMeasurement& at) {
  profile_.emplace(std::abs(request.speed_mps), request.distance_m, config_.accel_mps2);
  direction_ = request.speed_mps < 0.0 ? -1.0 : 1.0;
  start_ns_ = at.now_ns;
  start_position_m_ = at.position_m;
  theta_start_rad_ = at.theta_rad;
  last_ns_ = at.now_ns;
  model_theta_ = model_phi_ = 0.0;
  path_m_ = 0.0;
  sum_me_ = sum_mm_ = sum_ee_ = 0.0;
  cruise_velocity_sum_ = 0.0;
  cruise_samples_ = 0;
  coasting_ = false;
  resting_ = false;
  speed_loop_.reset(0.0, std::abs(at.velocity_mps));
  const double omega = std::sqrt(config_.gravity_mps2 / config_.rope_length_m);
  report_ = JogReport{};
  report_.id = request.id;
  report_.phase = JogPhase::kMoving;
  report_.reason = "moving";
  report_.speed_mps = request.speed_mps;
  report_.distance_m = request.distance_m;
  report_.initial_sway_rad = std::hypot(at.theta_rad, at.theta_dot_rad_s / omega);
}

// The pendulum under a cart moving at `cart_velocity_mps` along x: l theta'' + g theta = -x'',
// written with phi = theta' + x'/l as phi' = -(g/l) theta, theta' = phi - x'/l, so that the
// cart's velocity drives it without differentiating a measurement.
void JogSession::advance_model(double dt_s, double cart_velocity_mps) {
  const double w2 = config_.gravity_mps2 / config_.rope_length_m;
  double left = dt_s;
  while (left > 0.0) {
    const double h = std::min(kModelStepS, left);
    model_phi_ += h * (-w2 * model_theta_);
    model_theta_ += h * (model_phi_ - cart_velocity_mps / config_.rope_length_m);
    left -= h;
  }
  report_.expected_sway_rad = std::max(report_.expected_sway_rad, std::abs(model_theta_));
}

void JogSession::sample(const JogMeasurement& m) {
  if (!m.theta_new) return;
  const double measured = m.theta_rad - theta_start_rad_;
  sum_me_ += measured * model_theta_;
  sum_mm_ += measured * measured;
  sum_ee_ += model_theta_ * model_theta_;
  ++report_.theta_samples;
  report_.sway_peak_rad = std::max(report_.sway_peak_rad, std::abs(measured));
  const double norm = std::sqrt(sum_mm_ * sum_ee_);
  report_.sway_correlation = norm > 0.0 ? sum_me_ / norm : 0.0;
}

JogSetpoint JogSession::tick(const JogMeasurement& m) {
  JogSetpoint sp;
  if (!active()) return sp;
  const double t = seconds_between(start_ns_, m.now_ns);
  const double dt = std::max(0.0, seconds_between(last_ns_, m.now_ns));  // a late tick: its time
  last_ns_ = m.now_ns;
  report_.elapsed_s = t;
  report_.travel_m = m.position_m - start_position_m_;
  const double speed = std::abs(m.velocity_mps);
  // The path and the expected swing from the speed's magnitude along the commanded direction,
  // which is where the force (or the drive's loop) moves the cart whatever the feedback's sign.
  path_m_ += speed * dt;
  advance_model(dt, direction_ * speed);
  sample(m);
  // The guards look at magnitudes only: they hold whatever the feedback's sign.
  const double peak = profile_->peak_velocity_mps();
  if (speed > 2.0 * peak + kGuardSpeedMarginMps) {
    return finish(m, JogPhase::kAborted, "the cart went faster than twice the jog's speed", true);
  }
  if (std::abs(report_.travel_m) > 2.0 * profile_->distance_m() + kGuardDistanceMarginM) {
    return finish(m, JogPhase::kAborted, "the cart travelled more than twice the jog's distance",
                  true);
  }

  const bool csv = config_.drive_mode == drivers::cia402::Mode::kCyclicSynchronousVelocity;
  const control::JogProfilePoint p = profile_->at(t);
  const bool cruising = t >= profile_->ramp_s() && t < profile_->ramp_s() + profile_->cruise_s();
  if (cruising) {
    cruise_velocity_sum_ += m.velocity_mps;
    ++cruise_samples_;
    report_.mean_velocity_mps = cruise_velocity_sum_ / cruise_samples_;
  }
  // Torque mode also closes the path: a cart that broke away late from static friction (the
  // velocity loop's integral needs time) still covers the distance, within kPathTimeoutS.
  const double path_left_m = profile_->distance_m() - path_m_;
  const bool path_done =
      csv || path_left_m < kPathToleranceM || t >= profile_->duration_s() + kPathTimeoutS;
  if (report_.phase == JogPhase::kMoving && t >= profile_->duration_s() && path_done) {
    report_.phase = JogPhase::kSettling;
    report_.reason = "settling";
    settle_since_ns_ = m.now_ns;
  }
  if (report_.phase == JogPhase::kMoving) {
    sp.velocity_mps = csv ? direction_ * p.velocity_mps : 0.0;
    if (!csv) {
      const double reference =
          std::clamp(p.velocity_mps + (p.distance_m - path_m_) / kPathTimeConstantS, 0.0, peak);
      const double magnitude =
          speed_loop_.update(reference, speed, config_.moving_mass_kg * p.accel_mps2);
      sp.force_n = direction_ * magnitude;
    }
    return sp;
  }

  // Settling: CSV holds zero velocity (the drive's loop); CST brakes against the commanded
  // direction only, by the speed's magnitude, and coasts once the cart is slow: a brake force
  // kept on a cart that has stopped would push it backwards, and what "backwards" is the
  // feedback's sign cannot be trusted to say.
  if (!csv && !coasting_) {
    if (speed < config_.at_rest_velocity_mps) {
      coasting_ = true;
    } else {
      const double magnitude = std::min(0.0, speed_loop_.update(0.0, speed, 0.0));
      sp.force_n = direction_ * magnitude;
    }
  }
  if (speed < config_.at_rest_velocity_mps) {
    if (!resting_) {
      resting_ = true;
      rest_since_ns_ = m.now_ns;
    }
  } else {
    resting_ = false;
  }
  if (resting_ && seconds_between(rest_since_ns_, m.now_ns) >= config_.settle_hold_s) {
    // Back to ready only with signs the closed loop can live with: a feedback counted backwards,
    // or a payload swinging ahead of the command (one of invert_direction and invert_sign is
    // wrong), would make the scheme push the swing instead of damping it.
    const JogVerdict v = jog_verdict(report_, std::nullopt);
    if (v.encoder == EncoderFinding::kReversed) {
      return finish(m, JogPhase::kDone,
                    "the drive's feedback counted the move backwards: drive quick stop", true);
    }
    if (v.sway == SwayFinding::kLeads) {
      return finish(m, JogPhase::kDone,
                    "the payload swung ahead of the command (a sign is wrong): drive quick stop",
                    true);
    }
    return finish(m, JogPhase::kDone, "done", false);
  }
  if (seconds_between(settle_since_ns_, m.now_ns) > config_.settle_timeout_s) {
    return finish(m, JogPhase::kAborted, "the cart did not come to rest after the jog", true);
  }
  return sp;
}

JogSetpoint JogSession::finish(const JogMeasurement& m, JogPhase phase, const char* reason,
                               bool quick_stop) {
  report_.phase = phase;
  report_.reason = reason;
  report_.elapsed_s = seconds_between(start_ns_, m.now_ns);
  report_.drive_disabled = quick_stop;
  JogSetpoint sp;
  sp.finished = true;
  sp.return_to_ready = !quick_stop;
  return sp;
}

void JogSession::abort(std::int64_t now_ns, const char* reason) {
  if (!active()) return;
  report_.phase = JogPhase::kAborted;
  report_.reason = reason;
  report_.elapsed_s = seconds_between(start_ns_, now_ns);
}

}  // namespace antisway::core
