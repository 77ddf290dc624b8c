#pragma once
// The crane-family suite's metrics (README, "The crane-family suite"): each relative to the case's
// own timeline (its presses, its last release, its pushes), never to fixed windows.

#include <limits>
#include <optional>
#include <vector>

#include "daemon/ctl/trace_csv.hpp"

namespace antisway::scenario {

struct HeldInterval {
  double press_s = 0.0;
  double release_s = 0.0;
};

// What the metrics need to know about a case besides the trace.
struct SuiteTimeline {
  double speed_mps = 1.0;       // alpha
  double force_limit_n = 1000;  // min(force_max_n, -force_min_n) of the controller's limits
  double rope_length_m = 1.5;   // the plant's (true) rope length (a hoist's: where it ended)
  // With a hoist, when the rope came to rest for good (NaN: no hoist, or it never moved): the
  // residual windows below start no earlier, so that they judge the swing once both motions
  // have ended, on the rope where the hoist left it.
  double rope_still_s = std::numeric_limits<double>::quiet_NaN();
  double gravity_mps2 = 9.81;
  std::vector<HeldInterval> presses;  // every button press
  std::vector<double> push_starts_s;  // start of every external force on the cart
  // Thresholds of the definitions.
  double residual_delay_s = 1.0;    // the residual window starts this long after the last release
  double at_rest_mps = 0.01;        // the cart rests below this speed...
  double at_rest_hold_s = 0.5;      // ...held at least this long
  double settled_swing_m = 0.01;    // and the load's swing l |sin theta| stays below this
  double skip_after_press_s = 1.0;  // speed error: the first second of each press is not counted

  double last_release_s() const;     // NaN without presses
  double first_press_s() const;      // NaN without presses
  double pendulum_period_s() const;  // 2 pi sqrt(l / g), the plant's
  // The end of the after-release part: the first push that starts after the last release, or
  // +inf when none does.
  double cut_s() const;
};

struct SuiteMetrics {
  // Half the peak-to-peak theta over [last release + 1 s, + one pendulum period] (a hoist: from
  // the later of the release and rope_still_s, + 1 s), cut at cut_s()
  // and at the end of the trace: in degrees and as the load's swing l sin(.) in mm (NaN when the
  // trace ends before the window starts).
  double residual_swing_deg = 0.0;
  double residual_swing_mm = 0.0;
  double residual_from_s = 0.0, residual_to_s = 0.0;  // the window used
  // The rope the metrics used (a hoist's: where it ended) and its pendulum period.
  double rope_length_m = 0.0, pendulum_period_s = 0.0;
  // The same half peak-to-peak (mm) over one pendulum period from the moment the cart has come to
  // rest for good after the last release (the start of the final stretch of |v| < at_rest_mps,
  // which lasts until cut_s() or the end of the trace and at least at_rest_hold_s), cut likewise:
  // what is left once the cart has stopped, free of the braking swing that the window above still
  // holds when a stop takes longer than residual_delay_s (ZV: half a period). NaN: never at rest.
  double swing_after_stop_mm = 0.0;
  double stopped_s = 0.0;  // when the cart came to rest for good (NaN: never)
  // How far the cart travelled from the last release to where it rests for good (its position at
  // the cut or the end of the trace): the operator's overshoot of a stop, m. NaN: never at rest.
  double stop_distance_m = 0.0;
  // From the last release until the cart rests (|v| < at_rest_mps) and l |sin theta| <
  // settled_swing_m from then on, up to cut_s() or the end of the trace, for at least
  // at_rest_hold_s. NaN: never settled.
  double settling_s = 0.0;
  // Largest |theta| from the first press to the last release (while the operator drives), deg.
  double peak_sway_deg = 0.0;
  // RMS of (payload velocity - w) over the held time minus the first skip_after_press_s of each
  // press, in % of alpha. NaN when no press is longer than that.
  double rms_speed_error_pct = 0.0;
  // Total variation of the force per second of trace, over the force limit: sum |F_k - F_k-1| /
  // (duration * force limit), 1/s.
  double chatter_per_s = 0.0;
  // MPC solve wall times (absent without MPC), and the solves that did not reach the optimum
  // (iteration cap or other).
  std::optional<double> solve_us_median, solve_us_p99, solve_us_max;
  int solves_not_optimal = 0;
  // |estimated - true rope| / true rope in % at the end of the run (RopeLengthEstimator on the
  // simulated sensors); NaN when the swing never sufficed for an estimate.
  double rope_estimate_error_pct = std::numeric_limits<double>::quiet_NaN();
};

// Throws std::invalid_argument on an empty trace.
SuiteMetrics compute_suite_metrics(const std::vector<ctl::TraceRow>& trace,
                                   const SuiteTimeline& timeline,
                                   const std::vector<double>& solve_us, int solves_not_optimal);

// Nearest-rank percentile (p in (0, 100]) of a non-empty sample.
double percentile(std::vector<double> v, double p);

}  // namespace antisway::scenario
