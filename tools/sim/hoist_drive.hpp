#pragma once
// The hoist drive's own speed loop, as a CiA 402 drive in velocity mode runs it (issue 15): a
// speed reference in, the force on the rope out, the holding brake closed while disabled.
//
//  - The reference is clamped to +-max_speed_mps and ramped at max_accel_mps2 (the drive's
//    profile acceleration); disabling drops the ramp to 0.
//  - A PI speed loop on the ramped reference vr and the rope speed l':
//        e = vr - l',   F_h = I - Kp e,   I' = -Ki e,   Kp = m_t wb,   Ki = Kp wi,
//    with m_t the moving mass the drive was commissioned for (payload + drum referred to the
//    rope), wb the speed-loop bandwidth and wi the integral corner. On that rigid mass hanging
//    still (m_t l'' = m_t g - F_h) the loop is
//        v / vr = (Kp s + Ki) / (m_t s^2 + Kp s + Ki),
//    first order with bandwidth wb when wi = 0, and within a few per cent of it for wi << wb
//    (roots of s^2 + wb s + wb wi). The integrator holds the load's weight: it is preloaded with
//    the holding force when the brake opens (the drive takes the load over from the brake
//    without a sag), then tracks the rope tension's slow changes.
//  - F_h is clamped to [-max_force_n, max_force_n]; the integrator stops while the output is
//    clamped in the direction it would push further (no wind-up).
// Pure: no clock, the caller passes dt.

namespace antisway::sim {

struct HoistDriveParams {
  double speed_bandwidth_rad_s = 20.0;  // wb
  double integral_corner_rad_s = 2.0;   // wi (0: a P loop that needs the preload to hold)
  double tuned_mass_kg = 10.0;          // m_t
  double max_speed_mps = 0.5;
  double max_accel_mps2 = 0.5;
  double max_force_n = 400.0;
};

class HoistDrive {
 public:
  // Throws std::invalid_argument naming the parameter that is not positive (or negative, wi).
  explicit HoistDrive(const HoistDriveParams& p);
  // Enables the drive (brake opens) with the integrator taking over the holding force.
  void enable(double holding_force_n);
  // Disables the drive: the ramp and the integrator are cleared, the brake closes.
  void disable();
  bool enabled() const { return enabled_; }
  bool brake_closed() const { return !enabled_; }
  // One loop period: ramps towards the reference, then the PI law on the measured rope speed.
  // Returns the force on the rope (0 while disabled: the brake holds).
  double update(double speed_reference_mps, double rope_speed_mps, double dt_s);
  double ramped_reference_mps() const { return ramp_mps_; }
  double integrator_n() const { return integrator_n_; }
  const HoistDriveParams& params() const { return p_; }

 private:
  HoistDriveParams p_;
  bool enabled_ = false;
  double ramp_mps_ = 0.0;
  double integrator_n_ = 0.0;
};

}  // namespace antisway::sim
