#pragma once
// Frozen-inclinometer detection: "unchanged value while the cart accelerates" (issue 6).
//
// Why an unchanged reading is suspicious only while the cart's velocity changes: a payload on a
// rope of length l cannot follow a change dv of the cart's velocity at once. Quickly (well under a
// sway period), the payload keeps its velocity and the rope turns at th' = -dv / l; the swing that
// follows has the amplitude th'/wn = dv / (l wn) = dv wn / g (since l wn^2 = g). For the paper's
// crane, l = 1.5 m: wn = sqrt(9.81 / 1.5) = 2.557 rad/s (T = 2.46 s), so dv = 0.1 m/s swings the
// load by 0.1 * 2.557 / 9.81 = 0.026 rad = 1.49 deg, 150 steps of a 0.01 deg inclinometer, within
// a quarter period (0.61 s). Spread over tau = 0.5 s of constant acceleration, the swing is
// (dv / (g tau)) 2 |sin(wn tau / 2)| = 0.024 rad = 1.39 deg; and any acceleration a shows at least
// as the quasi-static lean a / g (0.2 m/s^2, i.e. 0.1 m/s in 0.5 s: 1.17 deg). A real sensor's
// reading must therefore change. A hanging load at rest (no velocity change) is never called
// frozen, however long its reading stays the same.
//
// The one motion that leaves the true angle constant while the cart accelerates is a perfectly
// constant acceleration with the swing already settled at -a/g for the whole span; then the sensor
// noise still moves the reading (the simulated inclinometer: 0.02 deg noise on 0.01 deg steps).
//
// Frozen = the sampled value has been bit-identical for at least frozen_after_s (from the sample
// that brought the value to the latest sample repeating it: evidence only, a silent sensor is the
// staleness check's business) AND over that same span the cart velocity changed by at least
// frozen_velocity_change_mps (max - min of the velocity seen on every tick since the value last
// changed). frozen() is evaluated on sample ticks and holds in between; a different value clears
// it. No allocation, no I/O, no clock of its own (the caller passes the loop time).

#include <cstdint>

namespace antisway::core {

struct InclinometerWatchConfig {
  double frozen_after_s = 0.5;
  double frozen_velocity_change_mps = 0.1;
};

class InclinometerWatch {
 public:
  // Throws std::invalid_argument naming the field for a non-positive or non-finite setting.
  explicit InclinometerWatch(const InclinometerWatchConfig& config = {});

  // Per loop tick: whether a new sample arrived this tick and its decoded angle, and the cart
  // velocity (a non-finite velocity is ignored). Returns frozen().
  bool update(std::int64_t now_ns, bool new_sample, double angle_rad, double cart_velocity_mps);
  bool frozen() const { return frozen_; }
  // From the sample that brought the current value to the latest sample repeating it; 0 before
  // the first sample.
  double unchanged_for_s() const;
  // The cart velocity range (max - min) seen since the value last changed; 0 before any.
  double velocity_change_mps() const;
  void reset();  // forget the value and the velocity range (as constructed)

  const InclinometerWatchConfig& config() const { return config_; }

 private:
  void note_velocity(double cart_velocity_mps);

  InclinometerWatchConfig config_;
  std::int64_t frozen_after_ns_ = 0;
  bool has_value_ = false;
  std::uint64_t value_bits_ = 0;
  std::int64_t since_ns_ = 0;        // the sample that brought the current value
  std::int64_t last_sample_ns_ = 0;  // the latest sample with that value
  double velocity_min_mps_ = 0.0;
  double velocity_max_mps_ = 0.0;
  bool has_velocity_ = false;
  bool frozen_ = false;
};

}  // namespace antisway::core
