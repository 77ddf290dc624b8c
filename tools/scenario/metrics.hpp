#pragma once

#include <optional>
#include <string>
#include <vector>

#include "daemon/ctl/trace_csv.hpp"
#include "tools/sim/timeline.hpp"

namespace antisway::scenario {

// The windows the metrics look at; the defaults are the paper's section V timeline.
struct MetricWindows {
  double speed_mps = 1.0;  // alpha
  double press_s = 1.0, release_s = 6.0;
  double tracking_from_s = 2.0, tracking_to_s = 6.0;
  double residual_from_s = 7.0, residual_to_s = 9.0;
  double disturbance_s = 9.0;
  double disturbance_residual_from_s = 12.0, disturbance_residual_to_s = 15.0;
  double at_rest_mps = 0.01;    // the cart has stopped once |v| stays below this...
  double at_rest_hold_s = 0.5;  // ...for this long
};

// The one window rule, for crane-scenario's runs and the lockstep runs against crane-sim alike:
// the first press and release and the first disturbance of the timeline; tracking from 1 s after
// the press to the release, residual sway from 1 s after the release to the disturbance, the
// disturbance's residual from 3 s after it to the end of the run.
MetricWindows metric_windows(const sim::Timeline& timeline, double reference_speed_mps,
                             double duration_s);

struct Metrics {
  double max_abs_theta_deg = 0;
  double residual_sway_deg = 0;         // half peak-to-peak theta over 7-9 s
  double overshoot_pct = 0;             // payload velocity above alpha while pressed, % of alpha
  double rise_time_95_s = 0;            // press to first payload velocity >= 0.95 alpha
  double rms_vel_error_mps = 0;         // payload velocity error over 2-6 s
  double disturbance_peak_dev_mps = 0;  // largest |payload velocity| after 9 s
  double disturbance_residual_sway_deg = 0;  // half peak-to-peak theta over 12-15 s
  double stop_distance_m = 0;                // cart travel from release until it rests
  double peak_force_n = 0;
  std::optional<double> mpc_solve_us_median;  // absent for schemes without MPC
  std::optional<double> mpc_solve_us_max;
};

// Half the peak-to-peak theta [rad] over the rows with from_s <= t <= to_s (0 when there are none).
double half_peak_to_peak_theta_rad(const std::vector<ctl::TraceRow>& trace, double from_s,
                                   double to_s);

Metrics compute_metrics(const std::vector<ctl::TraceRow>& trace, const MetricWindows& windows,
                        const std::vector<double>& solve_times_us);

// What ran, for the plots' legends (tools/scenario_io.py reads "scheme" and "estimator").
struct RunLabel {
  std::string scheme;      // control::to_string of the scheme
  bool estimator = false;  // the controller saw the Kalman estimate of simulated sensors
};

// Writes exactly the keys of Metrics (absent solve times as null), after the run's label when
// one is given.
void write_metrics_json(const std::string& path, const Metrics& m, const RunLabel* label = nullptr);
std::string metrics_json(const Metrics& m, const RunLabel* label = nullptr);

}  // namespace antisway::scenario
