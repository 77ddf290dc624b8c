// The crane's physical parameters (equation (1) of the paper) and hardware limits (10)-(11).
// Contract: plain values in SI units with the paper's crane as defaults; the state indices.
#pragma once

namespace antisway::control {

// Physical parameters of the pendulum-on-cart model of equation (1) of the paper.
struct CraneParams {
  double cart_mass_kg = 38.0;
  double payload_mass_kg = 10.0;
  double rope_length_m = 1.5;
  double cart_viscous_friction_ns_per_m = 20.0;  // C_c
  double rope_damping_nms_per_rad = 0.1;         // C_p
  double gravity_mps2 = 9.81;
};

// Hardware limits (10)-(11): force on the cart and cart velocity.
struct Limits {
  double force_min_n = -1000.0;
  double force_max_n = 1000.0;
  double cart_velocity_min_mps = -1.2;
  double cart_velocity_max_mps = 1.2;
  // Soft limit on the predicted sway angle |theta| (deg); 0 = none (the paper). When set, the
  // MPC's sway rows and its velocity rows become soft (slack variables with a penalty), so that
  // every solve stays feasible.
  double sway_max_deg = 0.0;
};

// Indices into the state vector x = (cart position, cart velocity, sway angle, sway rate).
enum StateIndex : int { kCartPos = 0, kCartVel = 1, kTheta = 2, kThetaDot = 3 };

}  // namespace antisway::control
