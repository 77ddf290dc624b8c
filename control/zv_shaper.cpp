#include "control/zv_shaper.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace antisway::control {

double zv_delay_s(double wn, double zeta) {
  return std::numbers::pi / (wn * std::sqrt(1.0 - zeta * zeta));
}

namespace {

std::size_t checked_delay_samples(double wn, double zeta, double period_s) {
  if (!std::isfinite(wn) || wn <= 0.0) {
    throw std::invalid_argument("ZvShaper: natural_frequency_rad_s must be finite and > 0, got " +
                                std::to_string(wn));
  }
  if (!std::isfinite(zeta) || zeta < 0.0 || zeta >= 1.0) {
    throw std::invalid_argument("ZvShaper: damping_ratio must be in [0, 1), got " +
                                std::to_string(zeta));
  }
  if (!std::isfinite(period_s) || period_s <= 0.0) {
    throw std::invalid_argument("ZvShaper: period_s must be finite and > 0, got " +
                                std::to_string(period_s));
  }
  const double delay = zv_delay_s(wn, zeta);
  const double samples = std::round(delay / period_s);
  if (samples > 1e8) {
    throw std::invalid_argument("ZvShaper: delay of " + std::to_string(delay) +
                                " s is too many periods of " + std::to_string(period_s) + " s");
  }
  return std::max<std::size_t>(1, static_cast<std::size_t>(samples));
}

}  // namespace

ZvShaper::ZvShaper(double natural_frequency_rad_s, double damping_ratio, double period_s,
                   double max_delay_s)
    : length_(checked_delay_samples(natural_frequency_rad_s, damping_ratio, period_s)),
      period_s_(period_s) {
  const double room =
      std::isfinite(max_delay_s) && max_delay_s > 0.0 ? std::round(max_delay_s / period_s) : 0.0;
  line_.assign(std::max(length_, static_cast<std::size_t>(std::min(room, 1e8))), 0.0);
  set_mode(natural_frequency_rad_s, damping_ratio);
}

void ZvShaper::set_mode(double wn, double zeta) {
  const double root = std::sqrt(1.0 - zeta * zeta);
  const double k = std::exp(-zeta * std::numbers::pi / root);
  a1_ = 1.0 / (1.0 + k);
  a2_ = k / (1.0 + k);
  exact_delay_s_ = zv_delay_s(wn, zeta);
}

bool ZvShaper::retune(double wn, double zeta, double value) {
  // Checked without throwing: this runs in the 1 kHz loop.
  if (!std::isfinite(wn) || wn <= 0.0 || !std::isfinite(zeta) || zeta < 0.0 || zeta >= 1.0) {
    return false;
  }
  const double samples = std::round(zv_delay_s(wn, zeta) / period_s_);
  if (!(samples <= static_cast<double>(line_.size()))) return false;
  const std::size_t length = std::max<std::size_t>(1, static_cast<std::size_t>(samples));
  length_ = length;
  set_mode(wn, zeta);
  reset(value);
  return true;
}

bool ZvShaper::follow(double wn, double zeta) {
  if (!std::isfinite(wn) || wn <= 0.0 || !std::isfinite(zeta) || zeta < 0.0 || zeta >= 1.0) {
    return false;
  }
  const double samples = std::round(zv_delay_s(wn, zeta) / period_s_);
  const double room = static_cast<double>(line_.size());
  const bool fits = samples <= room;
  length_ = std::max<std::size_t>(1, static_cast<std::size_t>(fits ? samples : room));
  set_mode(wn, zeta);
  return fits;
}

double ZvShaper::update(double input) {
  const std::size_t size = line_.size();
  const std::size_t back = head_ >= length_ ? head_ - length_ : head_ + size - length_;
  const double delayed = line_[back];
  line_[head_] = input;
  head_ = head_ + 1 == size ? 0 : head_ + 1;
  return a1_ * input + a2_ * delayed;
}

void ZvShaper::reset(double value) {
  std::fill(line_.begin(), line_.end(), value);
  head_ = 0;
}

double ZvShaper::delay_s() const { return static_cast<double>(length_) * period_s_; }

double ZvShaper::first_amplitude() const { return a1_; }

}  // namespace antisway::control
