#include "tools/sim/hoisting_crane.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "control/payload_velocity.hpp"

namespace antisway::sim {
namespace {

// (x, x', th, th', l, l')
struct Coordinates {
  double x, v, th, w, l, r;
};

Coordinates add_scaled(const Coordinates& a, const Coordinates& k, double h) {
  return {a.x + h * k.x, a.v + h * k.v, a.th + h * k.th,
          a.w + h * k.w, a.l + h * k.l, a.r + h * k.r};
}

// The mass matrix M = [[a, b, c], [b, d, 0], [c, 0, e]] of the header's equations at one state.
struct MassMatrix {
  double a, b, c, d, e;
  MassMatrix(const HoistingPlantParams& p, double th, double l) {
    const double mp = p.crane.payload_mass_kg;
    a = p.crane.cart_mass_kg + mp;
    b = mp * l * std::cos(th);
    c = mp * std::sin(th);
    d = mp * l * l;
    e = mp + p.drum_mass_kg;
  }
};

// How the cart moves during one integration interval: held by static friction, or sliding with
// the Coulomb force opposing `direction` (+1/-1; 0 without Coulomb friction). As NonlinearCrane.
struct Mode {
  bool stuck = false;
  double direction = 0.0;
};

class Dynamics {
 public:
  Dynamics(const HoistingPlantParams& p, double cart_force_n, double hoist_force_n,
           bool brake_closed)
      : p_(p), u_(cart_force_n), f_(hoist_force_n), brake_(brake_closed) {}

  // The right-hand sides r of M q'' = r (the header's equations) with the sliding friction of
  // `mode`.
  void rhs(const Coordinates& c, const Mode& mode, double& r1, double& r2, double& r3) const {
    const double mp = p_.crane.payload_mass_kg;
    const double g = p_.crane.gravity_mps2;
    const double s = std::sin(c.th), co = std::cos(c.th);
    r1 = u_ - p_.crane.cart_viscous_friction_ns_per_m * c.v + mp * c.l * c.w * c.w * s -
         2.0 * mp * c.r * c.w * co - mode.direction * p_.coulomb_sliding_n;
    r2 = -p_.crane.rope_damping_nms_per_rad * c.w - mp * g * c.l * s - 2.0 * mp * c.l * c.r * c.w;
    r3 = -f_ - p_.hoist_friction_ns_per_m * c.r + mp * c.l * c.w * c.w + mp * g * co;
  }

  Coordinates derivative(const Coordinates& c, const Mode& mode) const {
    double r1, r2, r3;
    rhs(c, mode, r1, r2, r3);
    const MassMatrix m(p_, c.th, c.l);
    if (mode.stuck) {  // x'' = 0: rows 2 and 3 alone
      return {0.0, 0.0, c.w, r2 / m.d, c.r, brake_ ? 0.0 : r3 / m.e};
    }
    if (brake_) {
      // l'' = 0: rows 1 and 2, det = mp l^2 (mc + mp sin^2 th) > 0 (today's plant).
      const double det = m.a * m.d - m.b * m.b;
      return {c.v, (r1 * m.d - m.b * r2) / det, c.w, (m.a * r2 - m.b * r1) / det, 0.0, 0.0};
    }
    // Rows 2 and 3 give th'' and l'' in terms of x''; row 1 then has the Schur complement
    // a - b^2/d - c^2/e = mc + mp sin^2 th m_h / (mp + m_h) > 0.
    const double schur = m.a - m.b * m.b / m.d - m.c * m.c / m.e;
    const double xdd = (r1 - m.b * r2 / m.d - m.c * r3 / m.e) / schur;
    return {c.v, xdd, c.w, (r2 - m.b * xdd) / m.d, c.r, (r3 - m.c * xdd) / m.e};
  }

  // The friction force that keeps the cart still (x' = x'' = 0), from row 1 with th'' and l''
  // of the held cart; its sign is the direction the cart would start moving in. Eliminating the
  // other rows gives schur x'' = holding - Coulomb, so the cart breaks away exactly when
  // |holding| exceeds the static level.
  double cart_holding_force(const Coordinates& c) const {
    const Mode held{true, 0.0};
    const Coordinates d = derivative(c, held);
    double r1, r2, r3;
    rhs(c, held, r1, r2, r3);
    const MassMatrix m(p_, c.th, c.l);
    return r1 - m.b * d.w - m.c * d.r;
  }

  // Row 3 with l'' = 0 solved for F_h: the force that holds the length, the cart moving as
  // `mode` says.
  double rope_holding_force(const Coordinates& c, const Mode& mode) const {
    const Dynamics held_rope(p_, u_, 0.0, true);
    const double xdd = held_rope.derivative(c, mode).v;
    const double mp = p_.crane.payload_mass_kg;
    return -p_.hoist_friction_ns_per_m * c.r + mp * c.l * c.w * c.w +
           mp * p_.crane.gravity_mps2 * std::cos(c.th) - mp * std::sin(c.th) * xdd;
  }

  Coordinates rk4(const Coordinates& c, double h, const Mode& mode) const {
    const Coordinates k1 = derivative(c, mode);
    const Coordinates k2 = derivative(add_scaled(c, k1, 0.5 * h), mode);
    const Coordinates k3 = derivative(add_scaled(c, k2, 0.5 * h), mode);
    const Coordinates k4 = derivative(add_scaled(c, k3, h), mode);
    const auto comb = [h](double y, double a, double b, double cc, double d) {
      return y + h / 6.0 * (a + 2.0 * b + 2.0 * cc + d);
    };
    return {comb(c.x, k1.x, k2.x, k3.x, k4.x),      comb(c.v, k1.v, k2.v, k3.v, k4.v),
            comb(c.th, k1.th, k2.th, k3.th, k4.th), comb(c.w, k1.w, k2.w, k3.w, k4.w),
            comb(c.l, k1.l, k2.l, k3.l, k4.l),      comb(c.r, k1.r, k2.r, k3.r, k4.r)};
  }

  // Time within (0, h) at which the cart velocity reaches zero, given that it changes sign over
  // the sliding step: regula falsi (Illinois), as NonlinearCrane.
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
  const HoistingPlantParams& p_;
  double u_;
  double f_;
  bool brake_;
};

double sign_of(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

Coordinates coordinates_of(const HoistingState& s) {
  return {s.cart_pos_m,      s.cart_vel_mps,  s.theta_rad,
          s.theta_dot_rad_s, s.rope_length_m, s.rope_speed_mps};
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("HoistingCrane: " + what);
}

bool positive(double v) { return v > 0.0 && std::isfinite(v); }
bool non_negative(double v) { return v >= 0.0 && std::isfinite(v); }

}  // namespace

HoistingCrane::HoistingCrane(const HoistingPlantParams& p) : p_(p) {
  const control::CraneParams& c = p.crane;
  require(positive(c.cart_mass_kg), "cart_mass_kg must be positive");
  require(positive(c.payload_mass_kg), "payload_mass_kg must be positive");
  require(positive(c.gravity_mps2), "gravity_mps2 must be positive");
  require(non_negative(c.cart_viscous_friction_ns_per_m),
          "cart_viscous_friction_ns_per_m must be non-negative");
  require(non_negative(c.rope_damping_nms_per_rad),
          "rope_damping_nms_per_rad must be non-negative");
  require(non_negative(p.drum_mass_kg), "drum_mass_kg must be non-negative");
  require(non_negative(p.hoist_friction_ns_per_m), "hoist_friction_ns_per_m must be non-negative");
  require(positive(p.min_rope_length_m), "min_rope_length_m must be positive");
  require(std::isfinite(p.max_rope_length_m) && p.max_rope_length_m > p.min_rope_length_m,
          "max_rope_length_m must be greater than min_rope_length_m");
  require(non_negative(p.coulomb_sliding_n), "coulomb_sliding_n must be non-negative");
  require(p.coulomb_static_n >= p.coulomb_sliding_n && std::isfinite(p.coulomb_static_n),
          "coulomb_static_n must be at least coulomb_sliding_n");
  require(non_negative(p.stick_velocity_mps), "stick_velocity_mps must be non-negative");
  require(positive(p.max_substep_s), "max_substep_s must be positive");
  HoistingState s;
  s.rope_length_m = c.rope_length_m;
  reset(s);
}

void HoistingCrane::reset(const HoistingState& s) {
  require(std::isfinite(s.cart_pos_m) && std::isfinite(s.cart_vel_mps) &&
              std::isfinite(s.theta_rad) && std::isfinite(s.theta_dot_rad_s) &&
              std::isfinite(s.rope_length_m) && std::isfinite(s.rope_speed_mps),
          "reset state must be finite");
  require(s.rope_length_m >= p_.min_rope_length_m && s.rope_length_m <= p_.max_rope_length_m,
          "reset rope_length_m must be within [min_rope_length_m, max_rope_length_m]");
  require(!s.brake_closed || s.rope_speed_mps == 0.0,
          "reset rope_speed_mps must be 0 with the brake closed");
  s_ = s;
  if (s_.cart_vel_mps != 0.0) s_.stuck = false;  // a moving cart is not held
  brake_dissipated_j_ = 0.0;
}

void HoistingCrane::step(double cart_force_n, double disturbance_n, double hoist_force_n,
                         double dt_s) {
  require(std::isfinite(dt_s) && dt_s >= 0.0, "step dt_s must be non-negative and finite");
  require(
      std::isfinite(cart_force_n) && std::isfinite(disturbance_n) && std::isfinite(hoist_force_n),
      "step forces must be finite");
  if (dt_s == 0.0) return;
  // Split dt evenly; the small factor keeps dt = k * max_substep from rounding up to k + 1.
  const int substeps =
      std::max(1, static_cast<int>(std::ceil(dt_s / p_.max_substep_s * (1.0 - 1e-12))));
  const double h = dt_s / substeps;
  const Dynamics dyn(p_, cart_force_n + disturbance_n, hoist_force_n, s_.brake_closed);
  const bool has_coulomb = p_.coulomb_static_n > 0.0 || p_.coulomb_sliding_n > 0.0;
  Coordinates c = coordinates_of(s_);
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
          std::abs(dyn.cart_holding_force(c)) <= p_.coulomb_static_n) {
        stuck = true;  // at rest (within the velocity band) and friction can hold it
        c.v = 0.0;
      }
      Mode mode;
      if (stuck) {
        const double hold = dyn.cart_holding_force(c);
        if (std::abs(hold) <= p_.coulomb_static_n) {
          c = dyn.rk4(c, remaining, Mode{true, 0.0});
          c.v = 0.0;
          remaining = 0.0;
          break;
        }
        stuck = false;  // break-away, in the direction of the unbalanced force
        mode.direction = sign_of(hold);
      } else {
        mode.direction = c.v != 0.0 ? sign_of(c.v) : sign_of(dyn.cart_holding_force(c));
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
      if (std::abs(dyn.cart_holding_force(c)) <= p_.coulomb_static_n) stuck = true;
    }
  }
  if (!(c.l >= p_.min_rope_length_m && c.l <= p_.max_rope_length_m)) {
    std::ostringstream what;
    what << "HoistingCrane: rope length " << c.l << " m left [" << p_.min_rope_length_m << ", "
         << p_.max_rope_length_m << "] m (rope speed " << c.r << " m/s, hoist force "
         << hoist_force_n << " N)";
    throw std::domain_error(what.str());
  }
  s_.cart_pos_m = c.x;
  s_.cart_vel_mps = c.v;
  s_.theta_rad = c.th;
  s_.theta_dot_rad_s = c.w;
  s_.rope_length_m = c.l;
  s_.rope_speed_mps = c.r;
  s_.stuck = stuck;
}

void HoistingCrane::close_brake() {
  if (s_.brake_closed) return;
  const double before = energy_j();
  // The brake's impulse J acts on l only: M dq' = e_l J with dl' = -l'. z = M^-1 e_l.
  const MassMatrix m(p_, s_.theta_rad, s_.rope_length_m);
  const double schur = m.a - m.b * m.b / m.d - m.c * m.c / m.e;
  const double z1 = -(m.c / m.e) / schur;
  const double z2 = -m.b * z1 / m.d;
  const double z3 = (1.0 - m.c * z1) / m.e;
  const double impulse = -s_.rope_speed_mps / z3;
  s_.cart_vel_mps += z1 * impulse;
  s_.theta_dot_rad_s += z2 * impulse;
  s_.rope_speed_mps = 0.0;
  s_.brake_closed = true;
  // Bounded friction cannot answer an impulse: a cart it held is knocked loose.
  if (z1 * impulse != 0.0) s_.stuck = false;
  brake_dissipated_j_ += before - energy_j();
}

void HoistingCrane::open_brake() { s_.brake_closed = false; }

double HoistingCrane::holding_force_n(double cart_force_n) const {
  const bool has_coulomb = p_.coulomb_static_n > 0.0 || p_.coulomb_sliding_n > 0.0;
  Mode mode;
  mode.stuck = has_coulomb && s_.stuck;
  mode.direction = has_coulomb && !mode.stuck ? sign_of(s_.cart_vel_mps) : 0.0;
  return Dynamics(p_, cart_force_n, 0.0, true).rope_holding_force(coordinates_of(s_), mode);
}

double HoistingCrane::payload_velocity_mps() const {
  // The rope's own speed moves the payload sideways too when the rope is not vertical.
  return control::payload_velocity_mps(s_.cart_vel_mps, s_.rope_length_m, s_.theta_rad,
                                       s_.theta_dot_rad_s) +
         s_.rope_speed_mps * std::sin(s_.theta_rad);
}

double HoistingCrane::energy_j() const {
  const double mc = p_.crane.cart_mass_kg;
  const double mp = p_.crane.payload_mass_kg;
  const double l = s_.rope_length_m;
  const double v = s_.cart_vel_mps, w = s_.theta_dot_rad_s, r = s_.rope_speed_mps;
  const double s = std::sin(s_.theta_rad), co = std::cos(s_.theta_rad);
  const double kinetic =
      0.5 * mc * v * v +
      0.5 * mp * (v * v + r * r + l * l * w * w + 2.0 * v * (r * s + l * w * co)) +
      0.5 * p_.drum_mass_kg * r * r;
  return kinetic - mp * p_.crane.gravity_mps2 * l * co;
}

}  // namespace antisway::sim
