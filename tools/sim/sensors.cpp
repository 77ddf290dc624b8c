#include "tools/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace antisway::sim {
namespace {

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

GaussianNoise::GaussianNoise(std::uint64_t seed) {
  // splitmix64 expands the seed so that nearby seeds give unrelated streams (and never all zero).
  for (auto& word : s_) word = splitmix64(seed);
}

std::uint64_t GaussianNoise::next_bits() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double GaussianNoise::next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Uniform in (0, 1]: the top 53 bits, shifted by one so that log() never sees zero.
  const double u1 = (static_cast<double>(next_bits() >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(next_bits() >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double phi = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(phi);
  has_spare_ = true;
  return r * std::cos(phi);
}

SensorChannel::SensorChannel(const SensorChannelParams& p, std::uint64_t seed, const char* name)
    : p_(p), noise_(seed) {
  const std::string who = std::string("sensor ") + name + ": ";
  if (!(p.noise_std >= 0.0) || !std::isfinite(p.noise_std)) {
    throw std::invalid_argument(who + "noise_std must be non-negative and finite");
  }
  if (!(p.resolution >= 0.0) || !std::isfinite(p.resolution)) {
    throw std::invalid_argument(who + "resolution must be non-negative and finite");
  }
  if (!std::isfinite(p.offset)) throw std::invalid_argument(who + "offset must be finite");
  if (p.delay_samples < 0 || p.delay_samples > 100000) {
    throw std::invalid_argument(who + "delay_samples must be in [0, 100000]");
  }
  ring_.assign(static_cast<std::size_t>(std::max(p.delay_samples, 1)), 0.0);
}

void SensorChannel::reset() {
  primed_ = false;
  head_ = 0;
}

double SensorChannel::sample(double true_value) {
  double reading = true_value + p_.offset + p_.noise_std * noise_.next();
  if (p_.resolution > 0.0) reading = p_.resolution * std::round(reading / p_.resolution);
  if (!primed_) {
    for (double& r : ring_) r = reading;
    primed_ = true;
  }
  if (p_.delay_samples == 0) return reading;
  // ring_[head_] holds the reading taken delay_samples samples ago; it leaves as this one enters.
  const double delayed = ring_[static_cast<std::size_t>(head_)];
  ring_[static_cast<std::size_t>(head_)] = reading;
  head_ = (head_ + 1) % static_cast<int>(ring_.size());
  return delayed;
}

CraneSensors::CraneSensors(const SensorParams& p)
    : p_(p),
      cart_position_(p.cart_position, p.seed * 3 + 0, "cart_position"),
      cart_velocity_(p.cart_velocity, p.seed * 3 + 1, "cart_velocity"),
      theta_(p.theta, p.seed * 3 + 2, "theta") {}

SensorReadings CraneSensors::sample(const PlantState& s) {
  return {cart_position_.sample(s.cart_pos_m), cart_velocity_.sample(s.cart_vel_mps),
          theta_.sample(s.theta_rad)};
}

void CraneSensors::reset() {
  cart_position_.reset();
  cart_velocity_.reset();
  theta_.reset();
}

SensorParams at_sample_period(SensorParams p, double from_period_s, double to_period_s) {
  for (SensorChannelParams* c : {&p.cart_position, &p.cart_velocity, &p.theta}) {
    c->delay_samples = static_cast<int>(
        std::lround(static_cast<double>(c->delay_samples) * from_period_s / to_period_s));
  }
  return p;
}

}  // namespace antisway::sim
