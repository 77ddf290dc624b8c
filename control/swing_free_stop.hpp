// Time-optimal swing-free stops of a cart carrying a pendulum, and the stop time the antisway
// scheme plans with.
// Contract: m/s, m/s^2, rad/s, s; pure functions, no allocation (the MPC thread calls them when
// the operator releases the button).
#pragma once

namespace antisway::control {

// The shortest stop in which a cart moving at speed_mps, its acceleration limited to
// +-accel_mps2, can be brought to rest with the load (natural frequency wn_rad_s) hanging still
// at the end, from a load at rest relative to the cart (small angles, no damping).
//
// The time-optimal stop of this linear system is bang-bang with two switches (Pontryagin:
// three states v, theta, theta_dot). The swing left at the end vanishes iff the acceleration's
// Fourier transform vanishes at wn, integral a(t) e^{i wn t} dt = 0; for the symmetric profile
// -A on [0, w - u], +A on [w - u, w + u], -A on [w + u, 2 w] that is
//   2 sin(wn u) = sin(wn w)        (the swing)
//   w = 2 u + speed / (2 A)        (the speed: the cart ends at rest)
// so with x = wn u and delta = wn speed / (2 A): 2 sin x = sin(2 x + delta), the smallest root
// in (0, pi / 2), and the stop takes 2 w. A drive too weak for this (delta >= pi: braking at
// full force alone takes at least a period) stops swing-free by braking for a whole number of
// periods. Throws std::invalid_argument on accel or wn <= 0 (or not finite).
struct SwingFreeStop {
  double duration_s = 0.0;  // 0 for a cart at rest
  // The profile: brake with accel_mps2 on [0, first_switch_s), accelerate with it on
  // [first_switch_s, second_switch_s), brake again until duration_s (braking against the motion).
  // The weak drive brakes throughout (both switches at duration_s) with speed / duration.
  double first_switch_s = 0.0;
  double second_switch_s = 0.0;
  double accel_mps2 = 0.0;
};
SwingFreeStop min_swing_free_stop(double speed_mps, double accel_mps2, double wn_rad_s);

// How fast the antisway scheme plans its release-triggered stop (AntiswayConfig): the shortest
// swing-free stop above with the share `force_share` of the force limit (the rest is left to the
// velocity loop and the friction it cancels), but never shorter than a third of the pendulum
// period: the length of the unity-magnitude ZV shaper, the shortest swing-free stop whose cart
// speed stays between 0 and the release speed (a stiffer drive would otherwise plan a stop
// that drives backwards, and one ever more sensitive to an error in the rope length).
struct StopTimeInput {
  double speed_mps = 0.0;      // the cart's speed at the release
  double force_limit_n = 0.0;  // min(force_max_n, -force_min_n)
  double force_used_n = 0.0;   // already taken (the cancelled unmodelled force), >= 0
  double total_mass_kg = 0.0;  // m_C + m_p of the model
  double wn_rad_s = 0.0;       // the plan's pendulum frequency
  double force_share = 0.8;
};
double planned_stop_time_s(const StopTimeInput& in);

}  // namespace antisway::control
