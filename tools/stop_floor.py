#!/usr/bin/python3
"""The least residual swing any force history leaves, per suite case (is the goal physical?).

The suite's residual swing is half the peak-to-peak sway over one pendulum period starting 1 s
after the last release. A stop that brakes for longer than that second still swings the load in
the window, which may look like a floor set by the crane. This finds the true floor under the
issue's own settling goal: over every force history within the case's force and speed limits
that brings the cart to rest (|v| <= 1 cm/s) with the load's swing under 10 mm within 1.5
pendulum periods of the release, from the plant state at the release of the given scheme's run,
the smallest residual swing in the case's own window (a linear program, HiGHS through scipy).

The model is the case's `plant` linearised (masses, rope, viscous friction, rope damping),
discretised with a zero-order hold at 10 ms; constant external forces acting through the whole
stop are known in advance; Coulomb friction counts as extra braking force both ways; the end
conditions are boxes that contain the suite's discs. Every one of these is a relaxation, so the
real floor is at least as high as what this prints; a 0 means the metric has no physical floor
on that case (the optimum keeps the load's deflection constant through the window).

    tools/stop_floor.py --suite DIR [--cases config/suite] [--scheme antisway] [--only CASE]

DIR is `crane-scenario --suite config/suite --out DIR --traces` output. Prints a Markdown table.
"""

import argparse
import csv
import math
import os
import sys

import numpy as np
import scipy.linalg
import scipy.optimize
import yaml

DT_S = 0.01
SETTLING_PERIODS = 1.5  # the settling goal
REST_SPEED_MPS = 0.01   # the suite's "at rest"
STILL_SWING_M = 0.010   # the suite's settling swing


def discrete_model(plant, dt_s):
    """x = (v, theta, theta_dot), input F; the linearised cart-pendulum with a zero-order hold."""
    mc, mp = plant["cart_mass_kg"], plant["payload_mass_kg"]
    l = plant["rope_length_m"]
    g = plant.get("gravity_mps2", 9.81)
    c = plant.get("cart_viscous_friction_ns_per_m", 0.0)
    cp = plant.get("rope_damping_nms_per_rad", 0.0)
    # Lagrange, linearised: M [x'', th''] = [F - c v, -cp th' - mp g l th].
    minv = np.linalg.inv(np.array([[mc + mp, mp * l], [mp * l, mp * l * l]]))
    acc = minv @ np.array([[-c, 0.0, 0.0, 1.0], [0.0, -mp * g * l, -cp, 0.0]])
    aug = np.zeros((4, 4))
    aug[:3, :3] = [[acc[0, 0], acc[0, 1], acc[0, 2]], [0.0, 0.0, 1.0],
                   [acc[1, 0], acc[1, 1], acc[1, 2]]]
    aug[:3, 3] = [acc[0, 3], 0.0, acc[1, 3]]
    e = scipy.linalg.expm(aug * dt_s)
    return e[:3, :3], e[:3, 3]


def state_at(trace_path, t_s):
    with open(trace_path, newline="") as f:
        best = min(csv.DictReader(f), key=lambda r: abs(float(r["t"]) - t_s))
    return np.array([float(best["cart_vel"]), float(best["theta"]), float(best["theta_dot"])])


def pushes(case, t_from_s, t_to_s):
    """The external force acting all through [t_from, t_to], and the first start of one after."""
    force, next_start = 0.0, math.inf
    for d in case.get("scenario", {}).get("disturbances", []) or []:
        start, end = d.get("start_s", 0.0), d.get("end_s", math.inf)
        if start <= t_from_s and end >= t_to_s:
            force += d["force_n"]
        elif start > t_from_s:
            next_start = min(next_start, start)
    return force, next_start


def floor_mm(case, row, trace_path):
    plant, limits = case["plant"], case["limits"]
    l = plant["rope_length_m"]
    wn = math.sqrt(plant.get("gravity_mps2", 9.81) / l)
    release_s = float(row["last_release_s"])
    window_from_s, window_to_s = float(row["residual_from_s"]), float(row["residual_to_s"])
    settle_s = release_s + SETTLING_PERIODS * float(row["pendulum_period_s"])
    push_n, next_push_s = pushes(case, release_s, max(window_to_s, settle_s))
    # The settling goal holds only up to the next push or the end of the run (the suite's cut).
    settle = settle_s <= min(next_push_s, float(case["scenario"]["duration_s"]))
    end_s = max(window_to_s, settle_s) if settle else window_to_s
    steps = int(math.ceil((end_s - release_s) / DT_S))
    ad, bd = discrete_model(plant, DT_S)
    coulomb = plant.get("coulomb_sliding_n", 0.0)

    # x_k = free_k + forced_k @ f: the state as an affine map of the forces, f in units of the
    # force limit (tens of kN on the 10 t crane against radians: unscaled, HiGHS lost precision).
    f_unit = max(abs(limits["force_max_n"]), abs(limits["force_min_n"]))
    free = np.zeros((steps + 1, 3))
    forced = np.zeros((steps + 1, 3, steps))
    free[0] = state_at(trace_path, release_s)
    for k in range(1, steps + 1):
        free[k] = ad @ free[k - 1] + bd * push_n
        forced[k, :, :k - 1] = ad @ forced[k - 1, :, :k - 1]
        forced[k, :, k - 1] = bd * f_unit
    n = steps + 2  # F_0 .. F_{steps-1}, U, L; minimise U - L with L <= theta <= U in the window
    cost = np.zeros(n)
    cost[-2], cost[-1] = 1.0, -1.0
    a_ub, b_ub = [], []

    def bound(k, i, lo, hi):
        r = np.zeros(n)
        r[:steps] = forced[k, i]
        a_ub.extend([r, -r])
        b_ub.extend([hi - free[k, i], free[k, i] - lo])

    for k in range(steps + 1):
        t = release_s + k * DT_S
        bound(k, 0, limits["cart_velocity_min_mps"], limits["cart_velocity_max_mps"])
        if window_from_s <= t <= window_to_s:
            up = np.zeros(n)
            up[:steps], up[-2] = forced[k, 1], -1.0
            lo = np.zeros(n)
            lo[:steps], lo[-1] = -forced[k, 1], 1.0
            a_ub.extend([up, lo])
            b_ub.extend([-free[k, 1], free[k, 1]])
        if settle and t >= settle_s - 1e-9:
            bound(k, 0, -REST_SPEED_MPS, REST_SPEED_MPS)
            bound(k, 1, -STILL_SWING_M / l, STILL_SWING_M / l)
            bound(k, 2, -STILL_SWING_M * wn / l, STILL_SWING_M * wn / l)
    f_bounds = ((limits["force_min_n"] - coulomb) / f_unit, (limits["force_max_n"] + coulomb) / f_unit)
    res = scipy.optimize.linprog(cost, A_ub=np.array(a_ub), b_ub=np.array(b_ub),
                                 bounds=[f_bounds] * steps + [(None, None)] * 2, method="highs")
    if res.status != 0:
        return None, res.message.split(".")[0]
    return l * math.sin(0.5 * max(0.0, res.x[-2] - res.x[-1])) * 1000.0, ""


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--suite", required=True, help="crane-scenario --suite --traces output")
    p.add_argument("--cases", default="config/suite")
    p.add_argument("--scheme", default="antisway")
    p.add_argument("--only", help="one case")
    a = p.parse_args()
    with open(os.path.join(a.suite, "suite.csv"), newline="") as f:
        rows = {(r["case"], r["scheme"]): r for r in csv.DictReader(f)}
    names = [a.only] if a.only else sorted({c for c, _ in rows})
    print(f"| case | floor of the residual swing [mm] | {a.scheme} [mm] |")
    print("|---|---:|---:|")
    for name in names:
        row = rows.get((name, a.scheme))
        trace = os.path.join(a.suite, "traces", name, a.scheme, "trace.csv")
        if row is None or not os.path.exists(trace):
            print(f"stop_floor.py: no {a.scheme} run or trace of {name} in {a.suite} (run the "
                  "suite with --traces)", file=sys.stderr)
            return 2
        with open(os.path.join(a.cases, name + ".yaml")) as f:
            case = yaml.safe_load(f)
        least, why = floor_mm(case, row, trace)
        shown = f"{least:.1f}" if least is not None else f"not solved ({why})"
        print(f"| `{name}` | {shown} | {float(row['residual_swing_mm']):.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
