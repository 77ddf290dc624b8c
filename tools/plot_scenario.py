#!/usr/bin/python3
"""Plot scenario runs like the paper's Figs. 4-9, all given schemes overlaid.

Usage: /usr/bin/python3 tools/plot_scenario.py --out DIR [--label NAME ...] [--print-events]
                                               [--print-labels] RUN_DIR [RUN_DIR ...]

Each RUN_DIR holds trace.csv (t, w, payload_vel, cart_pos, cart_vel, theta, theta_dot, force,
force_ff, disturbance; SI, theta in rad) and metrics.json, as written by crane-scenario or the
daemon. The scheme is --label (one per RUN_DIR, in order), else metrics.json's "scheme", else the
directory's basename; metrics.json's "estimator" is added to the legend, and a daemon's run (one
with loop_stats.json) is labelled "antiswayd (SCHEME)".
Writes fig4_reference.png, fig5_disturbance.png, fig6_payload_velocity.png, fig7_theta.png,
fig8_cart_velocity.png, fig9_force.png and overview.png into DIR; when a RUN_DIR also holds
hoist.csv (crane-scenario with a hoist: t, rope_length_m, rope_speed_mps, hoist_reference_mps),
fig10_rope_length.png too, and the overview gets the rope as a seventh panel.

What the figures show: the inputs (w, disturbance) drawn once when every run has the same (else
once per group of runs that share it); the reference w black dashed; the force as a 25 ms moving
median per run over the raw 1 kHz force drawn thin and faint behind (the MPC-PID's per-MPC-period
spikes would hide the other runs); the press, release and push times as thin vertical lines,
labelled, on every panel; the legends outside the axes.
"""

import argparse
import math
import os
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenario_io  # noqa: E402

# The paper draws the standard MPC red dashed and MPC-PID blue solid; the baselines get their own.
SCHEME_STYLES = {
    "mpc-pid": dict(color="tab:blue", linestyle="-"),
    "mpc": dict(color="tab:red", linestyle="--"),
    "zv-pid": dict(color="tab:green", linestyle=(0, (5, 1, 1, 1, 1, 1))),
    "zv-pid-fixed": dict(color="tab:olive", linestyle=(0, (2, 1))),
    "pid": dict(color="tab:gray", linestyle=":"),
    "antisway": dict(color="tab:purple", linestyle="-"),
}
FALLBACK_COLORS = ("tab:orange", "tab:pink", "tab:cyan", "tab:olive", "tab:brown")
# A daemon's run keeps its scheme's colour (when free) with its own dash, so that it stands apart
# from an offline run of the same scheme.
DAEMON_LINESTYLE = (0, (6, 2, 1, 2))
SECOND_RUN_LINESTYLE = (0, (4, 2))
# The inputs (w, disturbance): black, then greys for a second or third group of runs.
INPUT_COLORS = ("black", "0.5", "0.7")

# The force is smoothed over about one MPC period (24 ms in config/paper.yaml) for its line.
FORCE_MEDIAN_S = 0.025

# (file, title, y label, column, scale, kind): "input" is drawn once per group of runs that share
# it, "state" per run (with the reference w when the column is the payload velocity), "force" per
# run as the moving median over the faint raw force.
FIGURES = (
    ("fig4_reference.png", "Payload velocity reference", "w [m/s]", "w", 1.0, "input"),
    ("fig5_disturbance.png", "Disturbance force on the cart", "disturbance [N]", "disturbance", 1.0,
     "input"),
    ("fig6_payload_velocity.png", "Payload velocity", "payload velocity [m/s]", "payload_vel", 1.0,
     "state"),
    ("fig7_theta.png", "Sway angle", "θ [deg]", "theta", 180.0 / math.pi, "state"),
    ("fig8_cart_velocity.png", "Cart velocity", "cart velocity [m/s]", "cart_vel", 1.0, "state"),
    ("fig9_force.png", "Control force on the cart", "force [N]", "force", 1.0, "force"),
)
ROPE_FIGURE = ("fig10_rope_length.png", "Rope length (the hoist)", "rope length [m]",
               "rope_length_m", 1.0, "hoist")
INPUT_NAMES = {"w": "reference w", "disturbance": "disturbance"}
INPUT_DASHES = {"w": ("--", "-.", ":", (0, (8, 2))), "disturbance": ("-", "-.", ":", (0, (8, 2)))}
EVENT_LINESTYLES = {"press": "-", "release": "--", "push": ":"}


class Run:
    def __init__(self, run_dir, scheme, label, daemon, trace, hoist=None):
        self.dir, self.scheme, self.label = run_dir, scheme, label
        self.hoist = hoist
        self.daemon, self.trace = daemon, trace
        self.style = None


def assign_styles(runs):
    """Each run its scheme's colour and dash; a second run of a scheme (the daemon's, one with the
    estimator) a free colour, dashed, so that where it follows the first the first shows between.

    Where runs coincide the later would hide the earlier: the first run is drawn widest and lowest,
    each next one thinner on top, so a shared stretch shows as a wide line with thin ones inside.
    """
    used, seen = set(), set()
    last = max(len(runs) - 1, 1)
    for index, run in enumerate(runs):
        scheme = run.scheme.lower()
        style = dict(SCHEME_STYLES.get(scheme, {}))
        if scheme in seen or style.get("color") in used:
            style["linestyle"] = SECOND_RUN_LINESTYLE
            style.pop("color", None)
        if run.daemon:
            style["linestyle"] = DAEMON_LINESTYLE
        if not style.get("color"):
            free = [c for c in FALLBACK_COLORS if c not in used]
            style["color"] = free[0] if free else FALLBACK_COLORS[index % len(FALLBACK_COLORS)]
            style.setdefault("linestyle", "-")
        used.add(style["color"])
        seen.add(scheme)
        width = 1.0 + 2.0 * (len(runs) - 1 - index) / last if len(runs) > 1 else 1.3
        run.style = dict(style, linewidth=width, zorder=3 + 0.01 * index)


def merged_events(runs, tolerance_s=0.02):
    """The events of every run, one per kind and time (the daemon's press 2 ms later is the same)."""
    events = []
    for run in runs:
        for kind, when in scenario_io.trace_events(run.trace):
            if not any(k == kind and abs(t - when) <= tolerance_s for k, t in events):
                events.append((kind, when))
    events.sort(key=lambda e: e[1])
    return events


def input_groups(runs, column):
    """Runs grouped by an identical input column (same time grid and values)."""
    import numpy as np

    groups = []
    for run in runs:
        for group in groups:
            ref = group[0].trace
            if (len(ref["t"]) == len(run.trace["t"]) and np.allclose(ref["t"], run.trace["t"])
                    and np.allclose(ref[column], run.trace[column], rtol=0.0, atol=1e-9)):
                group.append(run)
                break
        else:
            groups.append([run])
    return groups


def moving_median(values, t, window_s):
    import numpy as np

    dt = float(np.median(np.diff(t))) if len(t) > 1 else window_s
    n = max(1, int(round(window_s / dt)))
    if n < 3 or len(values) < n:
        return values
    half = n // 2
    padded = np.pad(values, (half, n - 1 - half), mode="edge")
    return np.median(np.lib.stride_tricks.sliding_window_view(padded, n), axis=1)


def draw_inputs(ax, runs, column, scale, name):
    groups = input_groups(runs, column)
    dashes = INPUT_DASHES[column]
    for gi, group in enumerate(groups):
        if len(runs) == 1:
            label = name
        elif len(groups) == 1:
            label = f"{name} (the same for all {len(runs)} runs)"
        else:
            label = f"{name} of " + ", ".join(r.label for r in group)
        color = INPUT_COLORS[gi % len(INPUT_COLORS)]
        tr = group[0].trace
        ax.plot(tr["t"], tr[column] * scale, color=color, linestyle=dashes[gi % len(dashes)],
                linewidth=1.5, label=label, zorder=4)


def draw_events(ax, events, span):
    level, last = 0, None
    for kind, when in events:
        ax.axvline(when, color="0.3", linestyle=EVENT_LINESTYLES.get(kind, "-"), linewidth=0.8,
                   alpha=0.8, zorder=1)
        level = level + 1 if last is not None and when - last < 0.08 * span else 0
        last = when
        ax.text(when, 1.01 + 0.07 * level, f"{kind} {when:g} s", transform=ax.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=7, color="0.2", clip_on=False)


def draw_panel(ax, runs, events, figure, legend):
    _, title, ylabel, column, scale, kind = figure
    if kind == "input":
        draw_inputs(ax, runs, column, scale, INPUT_NAMES[column])
    elif kind == "hoist":
        for run in runs:
            if run.hoist is not None:
                ax.plot(run.hoist["t"], run.hoist[column] * scale, label=run.label, **run.style)
    elif kind == "state":
        for run in runs:
            ax.plot(run.trace["t"], run.trace[column] * scale, label=run.label, **run.style)
        if column == "payload_vel":
            draw_inputs(ax, runs, "w", 1.0, "reference w")
    else:
        for run in runs:
            t = run.trace["t"]
            ax.plot(t, run.trace[column] * scale, color=run.style["color"], linewidth=0.4,
                    alpha=0.3, zorder=1.5)
        for run in runs:
            t = run.trace["t"]
            ax.plot(t, moving_median(run.trace[column] * scale, t, FORCE_MEDIAN_S), label=run.label,
                    **run.style)
        title += f" (lines: {FORCE_MEDIAN_S * 1000:g} ms moving median; faint: raw)"
    t0 = min(float(r.trace["t"][0]) for r in runs)
    t1 = max(float(r.trace["t"][-1]) for r in runs)
    ax.set_xlim(t0, t1)
    draw_events(ax, events, max(t1 - t0, 1e-9))
    ax.set_title(title, pad=16, fontsize=10)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)


def figure_legend_entries(fig):
    """The (handle, label) of every labelled line of the figure's axes, each label once."""
    seen, handles, labels = set(), [], []
    for ax in fig.axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in seen:
                seen.add(lab)
                handles.append(h)
                labels.append(lab)
    return handles, labels


def read_runs(run_dirs, given_labels):
    if len(given_labels) > len(run_dirs):
        raise scenario_io.RunError(f"{len(given_labels)} --label given for {len(run_dirs)} run "
                                   "directories")
    runs = []
    for i, run_dir in enumerate(run_dirs):
        metrics = scenario_io.read_metrics(run_dir)  # a run without metrics is incomplete
        scheme, label = scenario_io.legend_label(
            run_dir, metrics, given_labels[i] if i < len(given_labels) else None)
        runs.append(Run(run_dir, scheme, label, scenario_io.is_daemon_run(run_dir),
                        scenario_io.read_trace(run_dir), scenario_io.read_hoist(run_dir)))
    return runs


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    parser.add_argument("--out", required=True, help="directory for the PNG files (created)")
    parser.add_argument("--label", action="append", default=[],
                        help="scheme name for the n-th RUN_DIR (repeat; default: metrics.json's "
                             "scheme, else the basename)")
    parser.add_argument("--dpi", type=int, default=120)
    parser.add_argument("--print-events", action="store_true",
                        help='print the marked events, one "KIND T" line each (T in s, 3 decimals)')
    parser.add_argument("--print-labels", action="store_true",
                        help='print the overview\'s legend entries, one "label TEXT" line each')
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    args = parser.parse_args(argv)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    try:
        runs = read_runs(args.run_dirs, args.label)
    except scenario_io.RunError as e:
        scenario_io.fail(str(e))
    assign_styles(runs)
    events = merged_events(runs)
    if args.print_events:
        for kind, when in events:
            print(f"{kind} {when:.3f}")

    os.makedirs(args.out, exist_ok=True)
    written = []
    hoisting = any(r.hoist is not None for r in runs)
    figures = FIGURES + ((ROPE_FIGURE,) if hoisting else ())
    for figure in figures:
        fig, ax = plt.subplots(figsize=(8.0, 3.8))
        draw_panel(ax, runs, events, figure, legend=True)
        fig.tight_layout()
        path = os.path.join(args.out, figure[0])
        fig.savefig(path, dpi=args.dpi, bbox_inches="tight")
        plt.close(fig)
        written.append(path)

    columns = 4 if hoisting else 3
    fig, axes = plt.subplots(2, columns, figsize=(16.0 * columns / 3, 8.4))
    for ax, figure in zip(axes.flat, figures):
        draw_panel(ax, runs, events, figure, legend=False)
    for ax in list(axes.flat)[len(figures):]:
        ax.set_visible(False)
    handles, labels = figure_legend_entries(fig)
    fig.suptitle("Scenario: " + ", ".join(r.label for r in runs))
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5), frameon=False,
               fontsize="medium")
    if args.print_labels:
        for label in (t.get_text() for t in fig.legends[0].get_texts()):
            print(f"label {label}")
    path = os.path.join(args.out, "overview.png")
    fig.savefig(path, dpi=args.dpi, bbox_inches="tight")
    plt.close(fig)
    written.append(path)

    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
