#!/usr/bin/python3
"""The crane-family suite's figure of its worst cases.

Usage: /usr/bin/python3 tools/plot_suite.py --suite DIR [--out FILE]

DIR is what `crane-scenario --suite CASES --out DIR` wrote: suite.csv, worst_cases.txt (one case
name per line) and traces/<case>/<scheme>/trace.csv. Writes DIR/worst_cases.png (or FILE): one row
per worst case, with the load's swing l sin(theta) in mm, the cart velocity over alpha and the force
over the force limit, every scheme overlaid; the residual-swing window is shaded and the press,
release and push times marked. The force is each scheme's 25 ms moving median over its raw force
drawn thin and faint behind; the legend is the figure's, above the rows.
"""

import argparse
import csv
import os
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenario_io  # noqa: E402
from plot_scenario import (SCHEME_STYLES, FALLBACK_COLORS, FORCE_MEDIAN_S,  # noqa: E402
                           draw_events, figure_legend_entries, moving_median)


def read_suite_csv(path):
    if not os.path.isfile(path):
        scenario_io.fail(f"{path}: no such file")
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", required=True, help="the suite's output directory")
    ap.add_argument("--out", help="figure file (default SUITE/worst_cases.png)")
    args = ap.parse_args()

    rows = read_suite_csv(os.path.join(args.suite, "suite.csv"))
    worst_path = os.path.join(args.suite, "worst_cases.txt")
    if not os.path.isfile(worst_path):
        scenario_io.fail(f"{worst_path}: no such file")
    with open(worst_path) as f:
        cases = [line.strip() for line in f if line.strip()]
    if not cases:
        scenario_io.fail(f"{worst_path}: no cases")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(len(cases), 3, figsize=(16, 3.2 * len(cases)), squeeze=False)
    for i, case in enumerate(cases):
        case_rows = [r for r in rows if r["case"] == case]
        if not case_rows:
            scenario_io.fail(f"suite.csv has no rows for case {case}")
        info = case_rows[0]
        rope = float(info["rope_length_m"])
        alpha = float(info["speed_mps"])
        f_lim = float(info["force_limit_n"])
        w_from, w_to = float(info["residual_from_s"]), float(info["residual_to_s"])
        swings = []
        events = None
        for k, r in enumerate(case_rows):
            scheme = r["scheme"]
            style = SCHEME_STYLES.get(scheme, dict(color=FALLBACK_COLORS[k % len(FALLBACK_COLORS)]))
            try:
                tr = scenario_io.read_trace(os.path.join(args.suite, "traces", case, scheme))
            except scenario_io.RunError as e:
                scenario_io.fail(str(e))
            t = tr["t"]
            if events is None:
                events = scenario_io.trace_events(tr)
            swing_mm = 1000.0 * rope * np.sin(tr["theta"])
            axes[i][0].plot(t, swing_mm, label=scheme, linewidth=1.0, **style)
            axes[i][1].plot(t, tr["cart_vel"] / alpha, label=scheme, linewidth=1.0, **style)
            force = tr["force"] / f_lim
            axes[i][2].plot(t, force, linewidth=0.4, alpha=0.3, zorder=1.5, color=style["color"])
            axes[i][2].plot(t, moving_median(force, t, FORCE_MEDIAN_S), label=scheme, linewidth=1.0,
                            zorder=3, **style)
            swings.append(f"{scheme} {float(r['residual_swing_mm']):.0f}")
        for ax in axes[i]:
            ax.axvspan(w_from, w_to, color="orange", alpha=0.15, linewidth=0)
            ax.set_xlim(float(t[0]), float(t[-1]))
            draw_events(ax, events or [], max(float(t[-1] - t[0]), 1e-9))
            ax.grid(True, alpha=0.3)
        axes[i][0].set_ylabel("load swing l sin θ [mm]")
        axes[i][1].set_ylabel("cart velocity / α")
        axes[i][2].set_ylabel(f"force / force limit ({FORCE_MEDIAN_S * 1000:g} ms median)")
        axes[i][0].set_title(f"{case}: residual swing [mm] " + ", ".join(swings), loc="left",
                             fontsize=9, pad=24)  # room for two rows of event labels
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    fig.suptitle("Crane-family suite: the worst cases (shaded: the residual-swing window)", y=1.005,
                 va="bottom")
    # Above the first row (outside every axes), one entry per scheme.
    handles, labels = figure_legend_entries(fig)
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.985), ncol=len(labels),
               frameon=False)
    out = args.out or os.path.join(args.suite, "worst_cases.png")
    fig.savefig(out, dpi=90, bbox_inches="tight")
    print(f"suite figure: {out}")


if __name__ == "__main__":
    main()
