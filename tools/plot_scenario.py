#!/usr/bin/python3
"""Plot scenario runs like the paper's Figs. 4-9, all given schemes overlaid.

Usage: /usr/bin/python3 tools/plot_scenario.py --out DIR [--label NAME ...] RUN_DIR [RUN_DIR ...]

Each RUN_DIR holds trace.csv (t, w, payload_vel, cart_pos, cart_vel, theta, theta_dot, force,
force_ff, disturbance; SI, theta in rad) and metrics.json, as written by crane-scenario. The scheme
name is the directory's basename unless --label gives it (one --label per RUN_DIR, in order).
Writes fig4_reference.png, fig5_disturbance.png, fig6_payload_velocity.png, fig7_theta.png,
fig8_cart_velocity.png, fig9_force.png and overview.png into DIR.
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
    "pid": dict(color="tab:gray", linestyle=":"),
}
FALLBACK_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:orange")

# (file, title, y label, column, scale, show reference w)
FIGURES = (
    ("fig4_reference.png", "Payload velocity reference", "w [m/s]", "w", 1.0, False),
    ("fig5_disturbance.png", "Disturbance force on the cart", "disturbance [N]", "disturbance", 1.0,
     False),
    ("fig6_payload_velocity.png", "Payload velocity", "payload velocity [m/s]", "payload_vel", 1.0,
     True),
    ("fig7_theta.png", "Sway angle", "θ [deg]", "theta", 180.0 / math.pi, False),
    ("fig8_cart_velocity.png", "Cart velocity", "cart velocity [m/s]", "cart_vel", 1.0, False),
    ("fig9_force.png", "Control force on the cart", "force [N]", "force", 1.0, False),
)


def style_for(name, index):
    style = SCHEME_STYLES.get(name.lower())
    if style is None:
        style = dict(color=FALLBACK_COLORS[index % len(FALLBACK_COLORS)], linestyle="-")
    return dict(style, linewidth=1.2)


def draw_panel(ax, runs, figure):
    _, title, ylabel, column, scale, show_reference = figure
    for index, (name, trace) in enumerate(runs):
        ax.plot(trace["t"], trace[column] * scale, label=name, **style_for(name, index))
    if show_reference:
        # The reference is the operator's, the same for every scheme: draw it once.
        ax.plot(runs[0][1]["t"], runs[0][1]["w"], color="gold", linestyle="-.", linewidth=1.4,
                label="w")
    ax.set_title(title)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    parser.add_argument("--out", required=True, help="directory for the PNG files (created)")
    parser.add_argument("--label", action="append", default=[],
                        help="scheme name for the n-th RUN_DIR (repeat; default: basename)")
    parser.add_argument("--dpi", type=int, default=120)
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    args = parser.parse_args(argv)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    try:
        names = scenario_io.run_labels(args.run_dirs, args.label)
        runs = []
        for name, run_dir in zip(names, args.run_dirs):
            scenario_io.read_metrics(run_dir)  # a run without metrics is incomplete: say so now
            runs.append((name, scenario_io.read_trace(run_dir)))
    except scenario_io.RunError as e:
        scenario_io.fail(str(e))

    os.makedirs(args.out, exist_ok=True)
    written = []
    for figure in FIGURES:
        fig, ax = plt.subplots(figsize=(7.0, 3.6))
        draw_panel(ax, runs, figure)
        fig.tight_layout()
        path = os.path.join(args.out, figure[0])
        fig.savefig(path, dpi=args.dpi)
        plt.close(fig)
        written.append(path)

    fig, axes = plt.subplots(2, 3, figsize=(16.0, 8.0))
    for ax, figure in zip(axes.flat, FIGURES):
        draw_panel(ax, runs, figure)
    fig.suptitle("Scenario: " + ", ".join(names))
    fig.tight_layout()
    path = os.path.join(args.out, "overview.png")
    fig.savefig(path, dpi=args.dpi)
    plt.close(fig)
    written.append(path)

    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
