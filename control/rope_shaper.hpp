// The ZV shaper of the crane's sway mode, with room to follow the rope: for the rope found from
// the swing (the open-loop fallback) and for the rope the hoist measures (zv-pid while hoisting).
// Contract: SI units; make_rope_shaper() allocates (the delay line), follow_rope() never does and
// never throws (the RT thread calls it); no I/O, threads or clocks.
#pragma once

#include "control/crane_params.hpp"
#include "control/zv_shaper.hpp"

namespace antisway::control {

// The delay line holds the delay of a rope this many times the model's (the rope estimator's own
// range, and a hoist's 1 m to 4 m): the delay grows with sqrt(l).
inline constexpr double kShaperRopeRoomFactor = 4.0;

// The shaper of the model's pendulum mode (pendulum_mode: wn = sqrt(g / l), zeta from the rope
// damping) with room for kShaperRopeRoomFactor times its rope, or for longest_rope_m when that
// is longer (a hoist's). Throws std::invalid_argument as pendulum_mode and ZvShaper do.
ZvShaper make_rope_shaper(const CraneParams& model, double period_s, double longest_rope_m = 0.0);

// The model's mode at rope_length_m, followed without a restart (ZvShaper::follow). false and
// nothing changed for a rope that is not finite and positive; false with the room's longest delay
// for a rope beyond the room.
bool follow_rope(ZvShaper& shaper, const CraneParams& model, double rope_length_m);

}  // namespace antisway::control
