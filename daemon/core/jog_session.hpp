#pragma once
// The bring-up jog (`antiswayctl jog`): a short move at low speed with anti-sway off, from which
// the commissioning engineer learns whether the drive's feedback and the inclinometer have the
// signs the controller assumes, before the first move under closed-loop control.
//
// Why it is safe with wrong signs: the move is open loop in time. In velocity mode (CSV) the
// drive gets the profile's target velocity (its own speed loop follows it); in torque mode (CST)
// the force has the commanded direction and only its size follows the *magnitude* of the
// measured speed, so a position or velocity actual of the wrong sign cannot turn the loop into a
// runaway. The move ends by time (JogProfile), and the cart is watched by magnitude too: faster
// than twice the jog's speed, or farther than twice its distance, and the drive quick-stops.
//
// What it measures: the encoder's travel and mean velocity against the command's sign, and the
// sway against the swing a lagging payload shows (the linear pendulum under a cart that moves
// the commanded way at the measured speed, JogProfile's sign convention), as a normalised
// correlation. In torque mode the speed's magnitude also closes the path (its integral) so that
// static friction, which holds the cart until the loop's integral breaks it away, does not cut
// the move short. Turning those into the YAML keys to
// change needs one fact no sensor here gives: which way the trolley really moved (a wrong
// drive.scaling.invert_direction turns command and feedback alike, so the encoder agrees either
// way). The operator says it; jog_verdict() combines the two.
//
// Pure: no I/O, clock or allocation; the loop calls it on its own thread.

#include <cstdint>
#include <optional>

#include "control/jog_profile.hpp"
#include "control/pid.hpp"
#include "daemon/core/jog_report.hpp"
#include "drivers/devices/cia402_state.hpp"

namespace antisway::core {

struct JogRequest {
  std::uint32_t id = 0;     // > 0; the answer carries it
  double speed_mps = 0.0;   // signed: > 0 towards +x, the forward button's direction
  double distance_m = 0.0;  // > 0
};

struct JogConfig {
  drivers::cia402::Mode drive_mode = drivers::cia402::Mode::kCyclicSynchronousTorque;
  double accel_mps2 = 0.25;
  double max_speed_mps = 0.25;  // and never above cart_velocity_limit_mps
  double max_distance_m = 1.0;
  double cart_velocity_limit_mps = 1.2;
  double rope_length_m = 1.5;
  double gravity_mps2 = 9.81;
  double moving_mass_kg = 48.0;   // cart and payload: the torque-mode feedforward m a
  control::PidConfig speed_loop;  // torque mode: on the speed's magnitude
  double at_rest_velocity_mps = 0.01;
  double settle_hold_s = 0.5;
  double settle_timeout_s = 5.0;
  // Less swing than this cannot show the inclinometer's sign over its noise (0.11 deg).
  double min_expected_sway_rad = 0.002;
  // A swing already there must be well below the one the jog makes, or it decides the sign.
  double max_initial_sway_fraction = 1.0 / 3.0;
};

// What the loop knows at the start and on each tick of the jog.
struct JogMeasurement {
  std::int64_t now_ns = 0;
  double position_m = 0.0;  // position actual (after the configured scaling)
  double velocity_mps = 0.0;
  double theta_rad = 0.0;        // measured; at the start the estimate
  double theta_dot_rad_s = 0.0;  // the estimate's (only used at the start)
  bool theta_new = false;        // a usable inclinometer sample arrived this tick
};

struct JogSetpoint {
  double velocity_mps = 0.0;     // CSV target velocity
  double force_n = 0.0;          // CST target force
  bool finished = false;         // the jog ended this tick (see report())
  bool return_to_ready = false;  // false: the drive must quick-stop and disable
};

class JogSession {
 public:
  // Throws std::invalid_argument for a bad configuration (the PID's own checks included).
  explicit JogSession(const JogConfig& config);

  // Whether `request` may start from `at`; a string literal saying why not, or nullptr. Checks
  // the request's ranges (the socket's reader checks them too, with numbers in its text), the
  // swing already there and whether the jog will swing the payload enough to be seen.
  const char* refusal(const JogRequest& request, const JogMeasurement& at) const;

  // Records a refusal as the report of `request` (it was never started).
  void refuse(const JogRequest& request, const char* reason);
  // Starts `request` (refusal() said nullptr). Throws nothing.
  void start(const JogRequest& request, const JogMeasurement& at);
  // While active: the set-point of this tick.
  JogSetpoint tick(const JogMeasurement& now);
  // Ends an active jog from outside (a button pressed, a stop or a fault elsewhere).
  void abort(std::int64_t now_ns, const char* reason);

  bool active() const {
    return report_.phase == JogPhase::kMoving || report_.phase == JogPhase::kSettling;
  }
  const JogReport& report() const { return report_; }
  const JogConfig& config() const { return config_; }

 private:
  void advance_model(double dt_s, double cart_velocity_mps);
  void sample(const JogMeasurement& m);
  JogSetpoint finish(const JogMeasurement& m, JogPhase phase, const char* reason, bool quick_stop);

  JogConfig config_;
  control::Pid speed_loop_;
  std::optional<control::JogProfile> profile_;
  double direction_ = 1.0;
  std::int64_t start_ns_ = 0;
  double start_position_m_ = 0.0;
  double theta_start_rad_ = 0.0;
  std::int64_t last_ns_ = 0;
  double model_theta_ = 0.0, model_phi_ = 0.0;
  double path_m_ = 0.0;  // the integral of the speed's magnitude
  double sum_me_ = 0.0, sum_mm_ = 0.0, sum_ee_ = 0.0;
  double cruise_velocity_sum_ = 0.0;
  std::uint32_t cruise_samples_ = 0;
  bool coasting_ = false;
  bool resting_ = false;
  std::int64_t rest_since_ns_ = 0;
  std::int64_t settle_since_ns_ = 0;
  JogReport report_{};
};

}  // namespace antisway::core
