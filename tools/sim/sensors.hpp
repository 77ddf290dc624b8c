#pragma once
// Simulated sensor chain: what the drive and the inclinometer report about the true plant state.
// Each channel adds a constant offset and seeded Gaussian noise, quantises to its resolution (like
// the device's integer object), then delays by a fixed number of samples. Deterministic for a given
// seed.

#include <cstdint>
#include <vector>

#include "tools/sim/nonlinear_crane.hpp"

namespace antisway::sim {

struct SensorChannelParams {
  double noise_std = 0.0;   // Gaussian, in the channel's SI unit
  double resolution = 0.0;  // quantisation step, 0 = none
  int delay_samples = 0;    // reading k describes the true value of sample k - delay_samples
  double offset = 0.0;      // constant bias added to the true value (e.g. inclinometer mounting)
};

constexpr double kDegToRad = 0.017453292519943295;

struct SensorParams {
  SensorChannelParams cart_position{0.0, 1e-5, 0, 0.0};  // encoder: 10 um counts
  SensorChannelParams cart_velocity{1e-3, 0.0, 0, 0.0};  // drive's velocity estimate
  SensorChannelParams theta{0.02 * kDegToRad, 0.01 * kDegToRad, 10,
                            0.0};  // inclinometer, 10 ms at 1 kHz
  std::uint64_t seed = 1;
};

// `p` sampled every `to_period_s` instead of every `from_period_s` (one sample per control cycle):
// each channel's delay keeps its length in seconds, rounded to whole samples.
SensorParams at_sample_period(SensorParams p, double from_period_s, double to_period_s);

// Small, fast, portable generator (xoshiro256**) with Box-Muller: the same numbers on every
// platform and standard library, unlike std::normal_distribution.
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed);
  double next();  // standard normal

 private:
  std::uint64_t next_bits();
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

class SensorChannel {
 public:
  // Throws std::invalid_argument naming the bad field (`name` is used in the message).
  SensorChannel(const SensorChannelParams& p, std::uint64_t seed, const char* name);
  // Feed the true value of this sample, get the reading available now. Until delay_samples
  // readings have been taken the output is the first reading (the device reports from power-up).
  double sample(double true_value);
  void reset();  // forget the history (keeps the noise sequence going)
  const SensorChannelParams& params() const { return p_; }

 private:
  SensorChannelParams p_;
  GaussianNoise noise_;
  std::vector<double> ring_;  // delay_samples entries (at least one), sized once
  int head_ = 0;
  bool primed_ = false;
};

struct SensorReadings {
  double cart_pos_m = 0.0;
  double cart_vel_mps = 0.0;
  double theta_rad = 0.0;
};

// The drive (cart position, velocity) and the inclinometer (theta), sampled together.
class CraneSensors {
 public:
  explicit CraneSensors(const SensorParams& p = SensorParams{});
  SensorReadings sample(const PlantState& s);
  void reset();
  const SensorParams& params() const { return p_; }

 private:
  SensorParams p_;
  SensorChannel cart_position_;
  SensorChannel cart_velocity_;
  SensorChannel theta_;
};

}  // namespace antisway::sim
