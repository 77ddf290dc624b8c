#pragma once
// The operator's and the world's timeline of a simulated run, shared by crane-scenario's files
// and crane-sim's: button presses (forward or backward, held from press_s to release_s; the
// hoist's up or down, `{axis: hoist, ...}` in the files, on their own list) and
// external force steps on the cart (start_s to end_s), and the run's length. Times are simulated
// seconds from the first step; a press or a force is active on [start, end).

#include <limits>
#include <vector>

namespace antisway::sim {

struct ButtonPress {
  bool forward = true;
  double press_s = 1.0;
  double release_s = 6.0;
};

struct HoistPress {
  bool up = true;  // up: the rope shortens
  double press_s = 1.0;
  double release_s = 3.0;
};

struct DisturbanceStep {
  double start_s = 9.0;
  double end_s = std::numeric_limits<double>::infinity();
  double force_n = 500.0;  // on the cart, positive forward
};

struct Timeline {
  std::vector<ButtonPress> buttons;  // the travel's
  std::vector<HoistPress> hoist_buttons;
  std::vector<DisturbanceStep> disturbances;
  // How long the run lasts (the paper's section V: 15 s); antiswayd-sim ends its run there when
  // no --duration is given.
  double duration_s = 15.0;

  bool forward_pressed(double t_s) const;
  bool backward_pressed(double t_s) const;
  bool hoist_up_pressed(double t_s) const;
  bool hoist_down_pressed(double t_s) const;
  double disturbance_n(double t_s) const;  // the sum of the active steps
  // The first press and its release (the first entry), NaN without buttons.
  double first_press_s() const;
  double first_release_s() const;
  double last_release_s() const;  // the latest release of any press, NaN without buttons
};

}  // namespace antisway::sim
