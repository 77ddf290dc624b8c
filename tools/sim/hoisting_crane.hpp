#pragma once
// The crane with a hoist: the pendulum on a cart of nonlinear_crane.hpp, with the rope length l as
// a third generalised coordinate driven by the hoist drum (issue 15). A separate class rather than
// an option of NonlinearCrane so that today's fixed-rope plant, its stick-slip friction and every
// scenario built on it stay exactly as they are; test_hoisting_crane checks that the two agree
// when the brake holds the rope.
//
// Coordinates q = (x, th, l): cart position, sway angle from the vertical, rope length from the
// pivot on the cart to the payload (a point mass on a massless, inextensible, taut rope). The
// payload is at (x + l sin th, -l cos th), so its velocity is
//   (x' + l' sin th + l th' cos th,  -l' cos th + l th' sin th).
// The drum (motor, gear and drum inertia referred to the rope: m_h = J / r_eff^2) turns with l'.
//
//   T = 1/2 mc x'^2 + 1/2 mp (x'^2 + l'^2 + l^2 th'^2 + 2 x' (l' sin th + l th' cos th))
//       + 1/2 m_h l'^2
//   V = -mp g l cos th                    (zero with the payload at the pivot's height)
//
// Generalised forces: the cart force u + d on x; the viscous cart friction -Cc x'; the rope's
// damping torque -Cp th' (as in today's plant); on l the hoist force -F_h (F_h > 0 pulls the rope
// in, i.e. holds the payload: at rest F_h = mp g) and the drum's viscous friction -Ch l'. The
// hoist force acts between drum and cart frame, so it does no work on x. Lagrange's equations:
//
//   (mc+mp) x'' + mp l cos th th'' + mp sin th l''
//       = u + d - Cc x' + mp l th'^2 sin th - 2 mp l' th' cos th
//   mp l cos th x'' + mp l^2 th''  = -Cp th' - mp g l sin th - 2 mp l l' th'
//   mp sin th x'' + (mp+m_h) l''   = -F_h - Ch l' + mp l th'^2 + mp g cos th
//
// Divided by mp l, the second is l th'' + 2 l' th' + x'' cos th + g sin th = -Cp th' / (mp l): the
// Coriolis term 2 l' th' makes a lifted load swing faster and with a larger angle, a lowered one
// slower and smaller. The third is the payload's weight (and its centrifugal pull) on the hoist.
// The rope tension (what the drum holds) is Tr = F_h + Ch l' + m_h l''. Power balance:
//   dE/dt = (u + d) x' - F_h l' - Cc x'^2 - Cp th'^2 - Ch l'^2 (- C_0 |x'| sliding),  E = T + V.
// With the brake closed, l' = 0 is a constraint and the first two equations are today's plant.
// Closing the brake on a moving rope stops the drum at once (a rigid brake): the impulse along l
// changes x' and th' too (M dq' = e_l J), and the energy that takes goes into the brake.
//
// Small-angle frequency at a fixed length with a free cart (Cc = Cp = 0): from the linearised
// first two equations, w^2 = g (mc + mp) / (mc l); with the cart held, w^2 = g / l.
//
// The cart's Coulomb friction sticks and slips as in NonlinearCrane (the same event handling:
// a held cart has x'' = 0 and the rows for th and l alone; it breaks away when the force needed
// to hold it exceeds the static level; a velocity zero inside a sub-step is found by regula
// falsi). Closing the brake knocks a held cart loose when the impulse reaches it.
// Not modelled: a slack rope (holding_force_n() < 0 is the sign of one, not handled), rope
// elasticity and mass. Integrated by RK4 with sub-steps <= max_substep_s, inputs held over a step.

#include "control/crane_params.hpp"

namespace antisway::sim {

struct HoistingPlantParams {
  control::CraneParams crane;            // crane.rope_length_m is the length before the first reset
  double drum_mass_kg = 0.0;             // m_h: drum, gear and motor inertia referred to the rope
  double hoist_friction_ns_per_m = 0.0;  // Ch: viscous friction of the drum, referred to the rope
  double min_rope_length_m = 0.1;        // the hook block at the drum: the plant cannot go shorter
  double max_rope_length_m = 20.0;       // the rope fully paid out
  double coulomb_static_n = 0.0;         // the cart's break-away friction (as PlantParams)
  double coulomb_sliding_n = 0.0;        // the cart's sliding friction
  double stick_velocity_mps = 1e-4;      // below this the cart is considered at rest
  double max_substep_s = 1e-4;           // RK4 sub-step limit
};

struct HoistingState {
  double cart_pos_m = 0.0;
  double cart_vel_mps = 0.0;
  double theta_rad = 0.0;
  double theta_dot_rad_s = 0.0;
  double rope_length_m = 1.5;
  double rope_speed_mps = 0.0;  // l': positive pays the rope out (lowers the payload)
  bool brake_closed = true;     // the hoist's holding brake: l' = 0
  bool stuck = true;            // the cart held by static friction (with Coulomb friction only)
};

class HoistingCrane {
 public:
  explicit HoistingCrane(const HoistingPlantParams& p);
  // Throws std::invalid_argument for a non-finite state, a length outside [min, max] or a moving
  // rope with the brake closed.
  void reset(const HoistingState& s);
  // Advances by dt_s with the cart force, its disturbance and the hoist force held constant. With
  // the brake closed the hoist force is ignored (the brake holds). Throws std::domain_error when
  // the rope length leaves [min_rope_length_m, max_rope_length_m] (the load hit the drum or the
  // rope ran out: the daemon's soft limits must stop the hoist before that).
  void step(double cart_force_n, double disturbance_n, double hoist_force_n, double dt_s);
  // Closes the brake: l' becomes 0 at once, with the impulse's effect on x' and th'.
  void close_brake();
  void open_brake();
  const HoistingState& state() const { return s_; }
  // The force the drum must hold to keep l'' = 0 in the present state under the cart force
  // (u + d): the brake's load, and what a drive releasing the brake must take over.
  double holding_force_n(double cart_force_n) const;
  double payload_velocity_mps() const;  // horizontal
  double energy_j() const;              // T + V as above (V = 0 at the pivot's height)
  double brake_dissipated_j() const { return brake_dissipated_j_; }  // by close_brake() so far
  const HoistingPlantParams& params() const { return p_; }

 private:
  HoistingPlantParams p_;
  HoistingState s_;
  double brake_dissipated_j_ = 0.0;
};

}  // namespace antisway::sim
