#include "tools/sim/nonlinear_crane.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "control/payload_velocity.hpp"

namespace antisway::sim {
namespace {

// (cart position, cart velocity, theta, theta_dot)
struct Coordinates {
  double x, v, th, w;
};

Coordinates add_scaled(const Coordinates& a, const Coordinates& k, double h) {
  return {a.x + h * k.x, a.v + h * k.v, a.th + h * k.th, a.w + h * k.w};
}

// How the cart is moving during one integration interval: held by static friction, or sliding
// with the Coulomb force opposing `direction` (+1/-1; 0 when there is no Coulomb friction).
struct Mode {
  bool stuck = false;
  double direction = 0.0;
};

class Dynamics {
 public:
  Dynamics(const PlantParams& p, double total_force_n) : p_(p), u_(total_force_n) {}

  // Theta'' of the pendulum when its pivot does not accelerate.
  double theta_accel_pivot_fixed(const Coordinates& c) const {
    const double mp = p_.crane.payload_mass_kg;
    const double l = p_.crane.rope_length_m;
    return -(p_.crane.rope_damping_nms_per_rad * c.w +
             mp * p_.crane.gravity_mps2 * l * std::sin(c.th)) /
           (mp * l * l);
  }

  // The friction force that keeps the cart still (x' = x'' = 0) from the cart equation; its sign
  // is the direction the cart would start moving in if friction let go. Eliminating theta'' from
  // the two equations gives (mc + mp sin^2 th) x'' = holding - Coulomb, so the cart breaks away
  // exactly when |holding| exceeds the static level.
  double holding_force(const Coordinates& c) const {
    const double mp = p_.crane.payload_mass_kg;
    const double l = p_.crane.rope_length_m;
    return u_ - mp * l * (std::cos(c.th) * theta_accel_pivot_fixed(c) - c.w * c.w * std::sin(c.th));
  }

  Coordinates derivative(const Coordinates& c, const Mode& mode) const {
    if (mode.stuck) return {0.0, 0.0, c.w, theta_accel_pivot_fixed(c)};
    const double mc = p_.crane.cart_mass_kg;
    const double mp = p_.crane.payload_mass_kg;
    const double l = p_.crane.rope_length_m;
    const double s = std::sin(c.th);
    const double co = std::cos(c.th);
    // Lagrange: M (x'', th'') = r with M = [[mc + mp, mp l cos], [mp l cos, mp l^2]].
    const double m11 = mc + mp;
    const double m12 = mp * l * co;
    const double m22 = mp * l * l;
    const double r1 = u_ - p_.crane.cart_viscous_friction_ns_per_m * c.v + mp * l * c.w * c.w * s -
                      mode.direction * p_.coulomb_sliding_n;
    const double r2 = -p_.crane.rope_damping_nms_per_rad * c.w - mp * p_.crane.gravity_mps2 * l * s;
    const double det = m11 * m22 - m12 * m12;  // = mp l^2 (mc + mp sin^2) > 0
    return {c.v, (r1 * m22 - m12 * r2) / det, c.w, (m11 * r2 - m12 * r1) / det};
  }

  Coordinates rk4(const Coordinates& c, double h, const Mode& mode) const {
    const Coordinates k1 = derivative(c, mode);
    const Coordinates k2 = derivative(add_scaled(c, k1, 0.5 * h), mode);
    const Coordinates k3 = derivative(add_scaled(c, k2, 0.5 * h), mode);
    const Coordinates k4 = derivative(add_scaled(c, k3, h), mode);
    return {c.x + h / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x),
            c.v + h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v),
            c.th + h / 6.0 * (k1.th + 2.0 * k2.th + 2.0 * k3.th + k4.th),
            c.w + h / 6.0 * (k1.w + 2.0 * k2.w + 2.0 * k3.w + k4.w)};
  }

  // Time within (0, h) at which the cart velocity reaches zero, given that it changes sign over
  // the sliding step. Regula falsi (Illinois): v(t) is smooth within one mode, so a few
  // iterations are exact to rounding.
  double zero_velocity_time(const Coordinates& c, double h, const Mode& mode) const {
    double t_lo = 0.0, v_lo = c.v;
    double t_hi = h, v_hi = rk4(c, h, mode).v;
    double t = h;
    int kept_side = 0;
    for (int i = 0; i < 30; ++i) {
      t = (t_lo * v_hi - t_hi * v_lo) / (v_hi - v_lo);
      const double v = rk4(c, t, mode).v;
      if (std::abs(v) <= 1e-14 || t_hi - t_lo <= 1e-15) break;
      if ((v > 0.0) == (v_lo > 0.0)) {
        t_lo = t;
        v_lo = v;
        if (kept_side == -1) v_hi *= 0.5;
        kept_side = -1;
      } else {
        t_hi = t;
        v_hi = v;
        if (kept_side == 1) v_lo *= 0.5;
        kept_side = 1;
      }
    }
    return t;
  }

 private:
  const PlantParams& p_;
  double u_;
};

double sign_of(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("NonlinearCrane: " + what);
}

}  // namespace

NonlinearCrane::NonlinearCrane(const PlantParams& p) : p_(p) {
  const control::CraneParams& c = p.crane;
  require(c.cart_mass_kg > 0.0 && std::isfinite(c.cart_mass_kg), "cart_mass_kg must be positive");
  require(c.payload_mass_kg > 0.0 && std::isfinite(c.payload_mass_kg),
          "payload_mass_kg must be positive");
  require(c.rope_length_m > 0.0 && std::isfinite(c.rope_length_m),
          "rope_length_m must be positive");
  require(c.gravity_mps2 > 0.0 && std::isfinite(c.gravity_mps2), "gravity_mps2 must be positive");
  require(
      c.cart_viscous_friction_ns_per_m >= 0.0 && std::isfinite(c.cart_viscous_friction_ns_per_m),
      "cart_viscous_friction_ns_per_m must be non-negative");
  require(c.rope_damping_nms_per_rad >= 0.0 && std::isfinite(c.rope_damping_nms_per_rad),
          "rope_damping_nms_per_rad must be non-negative");
  require(p.coulomb_sliding_n >= 0.0 && std::isfinite(p.coulomb_sliding_n),
          "coulomb_sliding_n must be non-negative");
  require(p.coulomb_static_n >= p.coulomb_sliding_n && std::isfinite(p.coulomb_static_n),
          "coulomb_static_n must be at least coulomb_sliding_n");
  require(p.stick_velocity_mps >= 0.0 && std::isfinite(p.stick_velocity_mps),
          "stick_velocity_mps must be non-negative");
  require(p.max_substep_s > 0.0 && std::isfinite(p.max_substep_s),
          "max_substep_s must be positive");
}

void NonlinearCrane::reset(const PlantState& s) {
  require(std::isfinite(s.cart_pos_m) && std::isfinite(s.cart_vel_mps) &&
              std::isfinite(s.theta_rad) && std::isfinite(s.theta_dot_rad_s),
          "reset state must be finite");
  s_ = s;
  if (s_.cart_vel_mps != 0.0) s_.stuck = false;  // a moving cart is not held
}

void NonlinearCrane::step(double force_n, double disturbance_n, double dt_s) {
  require(std::isfinite(dt_s) && dt_s >= 0.0, "step dt_s must be non-negative and finite");
  require(std::isfinite(force_n) && std::isfinite(disturbance_n), "step forces must be finite");
  if (dt_s == 0.0) return;
  // Split dt evenly; the small factor keeps dt = k * max_substep from rounding up to k + 1.
  const int substeps =
      std::max(1, static_cast<int>(std::ceil(dt_s / p_.max_substep_s * (1.0 - 1e-12))));
  const double h = dt_s / substeps;
  const Dynamics dyn(p_, force_n + disturbance_n);
  const bool has_coulomb = p_.coulomb_static_n > 0.0 || p_.coulomb_sliding_n > 0.0;
  Coordinates c{s_.cart_pos_m, s_.cart_vel_mps, s_.theta_rad, s_.theta_dot_rad_s};
  bool stuck = has_coulomb && s_.stuck;

  for (int i = 0; i < substeps; ++i) {
    if (!has_coulomb) {
      c = dyn.rk4(c, h, Mode{});
      continue;
    }
    double remaining = h;
    // Each pass either finishes the sub-step or ends it early at a velocity zero; a zero is
    // followed by sticking or by sliding away from it, so a few passes always suffice.
    constexpr int kMaxPasses = 4;
    for (int pass = 0; pass < kMaxPasses && remaining > 0.0; ++pass) {
      if (!stuck && std::abs(c.v) <= p_.stick_velocity_mps &&
          std::abs(dyn.holding_force(c)) <= p_.coulomb_static_n) {
        stuck = true;  // at rest (within the velocity band) and friction can hold it
        c.v = 0.0;
      }
      Mode mode;
      if (stuck) {
        const double hold = dyn.holding_force(c);
        if (std::abs(hold) <= p_.coulomb_static_n) {
          c = dyn.rk4(c, remaining, Mode{true, 0.0});
          c.v = 0.0;
          remaining = 0.0;
          break;
        }
        stuck = false;  // break-away, in the direction of the unbalanced force
        mode.direction = sign_of(hold);
      } else {
        mode.direction = c.v != 0.0 ? sign_of(c.v) : sign_of(dyn.holding_force(c));
      }
      const Coordinates end = dyn.rk4(c, remaining, mode);
      if (mode.direction * end.v >= 0.0 || pass == kMaxPasses - 1) {
        c = end;
        remaining = 0.0;
        break;
      }
      // The velocity crosses zero inside the step: integrate to the crossing, then decide again.
      const double t_zero = dyn.zero_velocity_time(c, remaining, mode);
      c = dyn.rk4(c, t_zero, mode);
      c.v = 0.0;
      remaining -= t_zero;
      const double hold = dyn.holding_force(c);
      if (std::abs(hold) <= p_.coulomb_static_n) stuck = true;
    }
  }
  s_.cart_pos_m = c.x;
  s_.cart_vel_mps = c.v;
  s_.theta_rad = c.th;
  s_.theta_dot_rad_s = c.w;
  s_.stuck = stuck;
}

double NonlinearCrane::payload_velocity_mps() const {
  return control::payload_velocity_mps(s_.cart_vel_mps, p_.crane.rope_length_m, s_.theta_rad,
                                       s_.theta_dot_rad_s);
}

double NonlinearCrane::energy_j() const {
  const double mc = p_.crane.cart_mass_kg;
  const double mp = p_.crane.payload_mass_kg;
  const double l = p_.crane.rope_length_m;
  const double v = s_.cart_vel_mps;
  const double w = s_.theta_dot_rad_s;
  const double kinetic =
      0.5 * (mc + mp) * v * v + mp * l * std::cos(s_.theta_rad) * v * w + 0.5 * mp * l * l * w * w;
  const double potential = mp * p_.crane.gravity_mps2 * l * (1.0 - std::cos(s_.theta_rad));
  return kinetic + potential;
}

}  // namespace antisway::sim
