"""Reading scenario run directories (trace.csv + metrics.json) for the plotting and table tools."""

import json
import os
import sys

TRACE_COLUMNS = ("t", "w", "payload_vel", "cart_pos", "cart_vel", "theta", "theta_dot", "force",
                 "force_ff", "disturbance")

# The keys crane-scenario writes to metrics.json, in the order the table shows them.
METRIC_KEYS = ("max_abs_theta_deg", "residual_sway_deg", "overshoot_pct", "rise_time_95_s",
               "rms_vel_error_mps", "disturbance_peak_dev_mps", "disturbance_residual_sway_deg",
               "stop_distance_m", "peak_force_n", "mpc_solve_us_median", "mpc_solve_us_max")


class RunError(Exception):
    """A run directory that cannot be read; the message names the file and what is wrong."""


def run_labels(run_dirs, labels):
    """Scheme names: the given labels in order, else each directory's basename."""
    labels = list(labels or [])
    if len(labels) > len(run_dirs):
        raise RunError(f"{len(labels)} --label given for {len(run_dirs)} run directories")
    names = []
    for i, run_dir in enumerate(run_dirs):
        if i < len(labels):
            names.append(labels[i])
        else:
            names.append(os.path.basename(os.path.normpath(run_dir)))
    return names


# antiswayd's real-time loop writes this next to its trace; crane-scenario's offline runs do not.
DAEMON_MARKER = "loop_stats.json"


def is_daemon_run(run_dir):
    """True for a run written by the daemon (antiswayd / antiswayd-sim): it holds DAEMON_MARKER."""
    return os.path.isfile(os.path.join(run_dir, DAEMON_MARKER))


def legend_label(run_dir, metrics, label=None):
    """(scheme, legend label) of a run.

    The scheme is the given label, else metrics.json's "scheme", else the directory's basename. An
    "estimator" in metrics.json (a name, or true) is added ("mpc-pid (estimator: kalman)"); a
    daemon's run says so ("antiswayd (antisway)").
    """
    scheme = label or metrics.get("scheme") or os.path.basename(os.path.normpath(run_dir))
    scheme = str(scheme)
    extras = []
    estimator = metrics.get("estimator")
    if estimator is True:
        extras.append("estimator")
    elif isinstance(estimator, str) and estimator and estimator.lower() not in ("none", "off"):
        extras.append(f"estimator: {estimator}")
    if is_daemon_run(run_dir) and not scheme.lower().startswith("antiswayd"):
        return scheme, f"antiswayd ({', '.join([scheme] + extras)})"
    return scheme, scheme + (f" ({', '.join(extras)})" if extras else "")


def trace_events(trace, merge_s=0.05):
    """The operator's and the disturbance's events of a trace, as [(kind, t)] sorted by time.

    "press": |w| leaves zero or w changes sign; "release": |w| returns to zero (the reference w
    is the operator's buttons: a step at each); "push": the disturbance force's magnitude steps up
    (a pulse's or a step's start). A reference or a force there from the first sample is a press
    or a push at the first sample. Events of one kind each within merge_s of the last (a ramp)
    merge into the first.
    """
    import numpy as np

    t = trace["t"]
    events = []
    w = trace["w"]
    w_tol = 1e-6 * max(1.0, float(np.max(np.abs(w))))
    on = np.abs(w) > w_tol
    sign = np.sign(np.where(on, w, 0.0))
    if on[0]:
        events.append(("press", float(t[0])))
    for i in np.nonzero(on[1:] != on[:-1])[0]:
        events.append(("press" if on[i + 1] else "release", float(t[i + 1])))
    for i in np.nonzero(on[1:] & on[:-1] & (sign[1:] != sign[:-1]))[0]:
        events.append(("press", float(t[i + 1])))
    d = np.abs(trace["disturbance"])
    d_tol = 1e-3 * max(1.0, float(np.max(d)))
    if d[0] > d_tol:
        events.append(("push", float(t[0])))
    for i in np.nonzero(d[1:] - d[:-1] > d_tol)[0]:
        events.append(("push", float(t[i + 1])))
    events.sort(key=lambda e: e[1])
    merged, last = [], {}
    for kind, when in events:
        if kind not in last or when - last[kind] > merge_s:
            merged.append((kind, when))
        last[kind] = when
    return merged


def read_trace(run_dir):
    """trace.csv as a dict column name -> numpy array (all of TRACE_COLUMNS present)."""
    import numpy as np

    path = os.path.join(run_dir, "trace.csv")
    if not os.path.isfile(path):
        raise RunError(f"{path}: no such file")
    with open(path, newline="") as f:
        header = f.readline().strip().split(",")
    header = [h.strip() for h in header]
    missing = [c for c in TRACE_COLUMNS if c not in header]
    if missing:
        raise RunError(f"{path}: header lacks column(s) {', '.join(missing)} (has {', '.join(header)})")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise RunError(f"{path}: {e}") from e
    if data.shape[0] == 0:
        raise RunError(f"{path}: no data rows")
    if data.shape[1] != len(header):
        raise RunError(f"{path}: {data.shape[1]} values per row but {len(header)} header columns")
    return {name: data[:, i] for i, name in enumerate(header)}


HOIST_COLUMNS = ("t", "rope_length_m", "rope_speed_mps", "hoist_reference_mps")


def read_hoist(run_dir):
    """hoist.csv (crane-scenario with a hoist) as a dict column -> numpy array, or None without."""
    import numpy as np

    path = os.path.join(run_dir, "hoist.csv")
    if not os.path.isfile(path):
        return None
    with open(path, newline="") as f:
        header = [h.strip() for h in f.readline().strip().split(",")]
    if tuple(header) != HOIST_COLUMNS:
        raise RunError(f"{path}: header is {','.join(header)}, not {','.join(HOIST_COLUMNS)}")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise RunError(f"{path}: {e}") from e
    if data.shape[0] == 0 or data.shape[1] != len(header):
        raise RunError(f"{path}: no data rows, or not {len(header)} values per row")
    return {name: data[:, i] for i, name in enumerate(header)}


def read_metrics(run_dir):
    """metrics.json as a dict (must be a JSON object)."""
    path = os.path.join(run_dir, "metrics.json")
    if not os.path.isfile(path):
        raise RunError(f"{path}: no such file")
    try:
        with open(path) as f:
            metrics = json.load(f)
    except json.JSONDecodeError as e:
        raise RunError(f"{path}: line {e.lineno}: {e.msg}") from e
    if not isinstance(metrics, dict):
        raise RunError(f"{path}: expected a JSON object")
    return metrics


def fail(message):
    print(f"{os.path.basename(sys.argv[0])}: {message}", file=sys.stderr)
    sys.exit(2)
