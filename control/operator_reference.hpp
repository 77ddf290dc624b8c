// Equation (6): the operator's two buttons as a payload velocity reference (m/s).
// Contract: constexpr, pure; the RT loop calls it every tick.
#pragma once

namespace antisway::control {

// Equation (6): forward -> +alpha, backward -> -alpha, neither or both -> 0.
constexpr double operator_reference(bool forward, bool backward, double speed_mps) {
  if (forward == backward) return 0.0;
  return forward ? speed_mps : -speed_mps;
}

}  // namespace antisway::control
