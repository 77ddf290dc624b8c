#include "tools/sim/timeline.hpp"

#include <algorithm>
#include <cmath>

namespace antisway::sim {

bool Timeline::forward_pressed(double t_s) const {
  for (const auto& b : buttons) {
    if (b.forward && t_s >= b.press_s && t_s < b.release_s) return true;
  }
  return false;
}

bool Timeline::backward_pressed(double t_s) const {
  for (const auto& b : buttons) {
    if (!b.forward && t_s >= b.press_s && t_s < b.release_s) return true;
  }
  return false;
}

bool Timeline::hoist_up_pressed(double t_s) const {
  for (const auto& b : hoist_buttons) {
    if (b.up && t_s >= b.press_s && t_s < b.release_s) return true;
  }
  return false;
}

bool Timeline::hoist_down_pressed(double t_s) const {
  for (const auto& b : hoist_buttons) {
    if (!b.up && t_s >= b.press_s && t_s < b.release_s) return true;
  }
  return false;
}

double Timeline::disturbance_n(double t_s) const {
  double f = 0.0;
  for (const auto& d : disturbances) {
    if (t_s >= d.start_s && t_s < d.end_s) f += d.force_n;
  }
  return f;
}

double Timeline::first_press_s() const {
  return buttons.empty() ? std::nan("") : buttons.front().press_s;
}

double Timeline::first_release_s() const {
  return buttons.empty() ? std::nan("") : buttons.front().release_s;
}

double Timeline::last_release_s() const {
  double t = std::nan("");
  for (const auto& b : buttons) t = std::isnan(t) ? b.release_s : std::max(t, b.release_s);
  return t;
}

}  // namespace antisway::sim
