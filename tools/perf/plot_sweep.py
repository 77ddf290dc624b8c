#!/usr/bin/python3
"""Heat-maps of residual sway from the robustness sweep, mpc and mpc-pid side by side.

Usage: /usr/bin/python3 tools/perf/plot_sweep.py SWEEP_CSV OUT_PNG

SWEEP_CSV is what perf_robustness_sweep --csv writes. Top row: cart mass x rope length at
Coulomb 150 N (slice mass_rope); bottom row: Coulomb friction x rope length at 49.4 kg (slice
coulomb_rope). One colour scale per row, so the two schemes compare directly.
"""

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SCHEMES = ("mpc", "mpc-pid")
SLICES = (
    ("mass_rope", "cart_mass_kg", "plant cart mass [kg] (Coulomb 150 N)"),
    ("coulomb_rope", "coulomb_n", "plant Coulomb friction [N] (cart 49.4 kg)"),
)


def grid(rows, slice_name, scheme, x_key):
    sel = [r for r in rows if r["slice"] == slice_name and r["scheme"] == scheme]
    xs = sorted({float(r[x_key]) for r in sel})
    ys = sorted({float(r["rope_length_m"]) for r in sel})
    z = np.full((len(ys), len(xs)), np.nan)
    for r in sel:
        z[ys.index(float(r["rope_length_m"])), xs.index(float(r[x_key]))] = float(
            r["residual_sway_deg"])
    return xs, ys, z


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with open(argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.stderr.write(f"{argv[1]}: no rows\n")
        return 1
    fig, axes = plt.subplots(len(SLICES), len(SCHEMES), figsize=(11, 9))
    fig.subplots_adjust(hspace=0.4)
    for row, (slice_name, x_key, x_label) in enumerate(SLICES):
        grids = [grid(rows, slice_name, s, x_key) for s in SCHEMES]
        vmax = max(np.nanmax(g[2]) for g in grids)
        for col, (scheme, (xs, ys, z)) in enumerate(zip(SCHEMES, grids)):
            ax = axes[row][col]
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis", vmin=0.0, vmax=vmax,
                           extent=(xs[0] - 0.5 * (xs[1] - xs[0]), xs[-1] + 0.5 * (xs[1] - xs[0]),
                                   ys[0] - 0.5 * (ys[1] - ys[0]), ys[-1] + 0.5 * (ys[1] - ys[0])))
            ax.set_title(f"{scheme}: residual sway [deg]")
            ax.set_xlabel(x_label)
            ax.set_ylabel("plant rope length [m]")
            # The controller's model (Table I: 38 kg cart in the model, 1.5 m rope).
            ax.axhline(1.5, color="white", linestyle=":", linewidth=1)
        fig.colorbar(im, ax=list(axes[row]), shrink=0.9, label="residual sway [deg]")
    fig.suptitle("Residual sway 7-9 s, paper scenario; controller model stays Table I (1.5 m rope)")
    fig.savefig(argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
