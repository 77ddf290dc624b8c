#!/usr/bin/python3
"""Log-log plot of condensing and solve time against the prediction horizon, one line per N_C.

Usage: /usr/bin/python3 tools/perf/plot_scaling.py SCALING_CSV OUT_PNG

SCALING_CSV is what perf_scaling --csv writes (np, nc, condense_us, active_set_median_us,
active_set_p99_us, ipopt_median_us, ...).
"""

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with open(argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.stderr.write(f"{argv[1]}: no rows\n")
        return 1
    ncs = sorted({int(r["nc"]) for r in rows})
    series = [
        ("condense_us", "condensing (once per parameter set)"),
        ("active_set_median_us", "active-set solve, median"),
        ("active_set_p99_us", "active-set solve, p99"),
        ("ipopt_median_us", "Ipopt solve, median"),
    ]
    fig, axes = plt.subplots(1, len(series), figsize=(4.2 * len(series), 4.0), sharey=True)
    for ax, (key, title) in zip(axes, series):
        for nc in ncs:
            pts = sorted((int(r["np"]), float(r[key])) for r in rows if int(r["nc"]) == nc)
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], marker="o", label=f"N_C = {nc}")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("prediction horizon N_P")
        ax.set_xticks([30, 60, 120, 240])
        ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("time [us]")
    axes[0].legend()
    fig.suptitle("MPC cost against problem size (log-log)")
    fig.tight_layout()
    fig.savefig(argv[2], dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
