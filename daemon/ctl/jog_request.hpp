#pragma once
// The control socket's `jog AXIS SPEED DISTANCE` request: the bring-up jog of one axis (today
// only "trolley"), SPEED in m/s signed (> 0 towards +x, the forward button's way), DISTANCE in m.
// The limits are the jog's (core::JogConfig) so that the operator's error names them.

#include <string>
#include <string_view>
#include <variant>

namespace antisway::ctl {

struct JogCommand {
  std::string axis;
  double speed_mps = 0.0;
  double distance_m = 0.0;
};

struct JogLimits {
  double max_speed_mps = 0.25;
  double max_distance_m = 1.0;
};

// The command, or the error text (without "error: ") naming the argument that is wrong.
std::variant<JogCommand, std::string> parse_jog_arguments(std::string_view arguments,
                                                          const JogLimits& limits);

// What the daemon answers: accepted with its id, or the reason it was refused.
struct JogStartResult {
  bool accepted = false;
  unsigned id = 0;
  std::string message;
};

}  // namespace antisway::ctl
