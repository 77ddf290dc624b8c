#pragma once

namespace antisway::control {

// Equation (6): forward -> +alpha, backward -> -alpha, neither or both -> 0.
constexpr double operator_reference(bool forward, bool backward, double speed_mps) {
  if (forward == backward) return 0.0;
  return forward ? speed_mps : -speed_mps;
}

}  // namespace antisway::control
