#!/usr/bin/env python3
"""The soak's judge (tools/soak.sh): the invariants over a finished run's DIR, and the report.

Usage: soak_judge.py DIR   (exit 0: every invariant held; 1: one did not, the report says which)

Reads DIR/faults.json (the drawn timeline), trace.csv (the plant, streamed), states.csv (every
change of the supervisor state and latches, simulated time), resets.csv and monitor.csv (the
operator's), rss.csv, loop_stats.json, daemon.log and exit_status. The bounds are tools/soak.sh's.
"""
import bisect
import csv
import json
import math
import os
import re
import sys
from array import array

LIMIT_MPS, MARGIN_MPS = 1.2, 0.1  # config/sim/daemon-sim.yaml (paper.yaml's limits)
IO_BOUND_S = 0.13
INCLINOMETER_BOUND_S = 0.05
DRIVE_FEEDBACK_BOUND_S = 0.05  # safety.drive_feedback_stale_s 20 ms and as many SYNCs, a tick or more
FROZEN_CHANGE_MPS, FROZEN_AFTER_S = 0.12, 0.2
REACTION_BOUND_S = {("io", "silent"): IO_BOUND_S,
                    ("inclinometer", "silent"): INCLINOMETER_BOUND_S,
                    ("inclinometer", "out_of_range"): INCLINOMETER_BOUND_S,
                    ("inclinometer", "frozen"): INCLINOMETER_BOUND_S,
                    ("drive", "emcy"): 0.01,
                    ("drive", "silent"): DRIVE_FEEDBACK_BOUND_S,
                    ("drive", "disconnected"): DRIVE_FEEDBACK_BOUND_S}
REST_MPS, REST_BOUND_S = 0.02, 3.0
RESET_ACCEPTED_WITHIN_S, OUT_OF_FAULT_S = 15.0, 3.0
RSS_GROWTH_BOUND_KB = 2048
OVERRUNS_PER_MINUTE = 200
MAX_ABS_ANGLE_RAD = 0.5  # config/sim/daemon-sim.yaml inclinometer.max_abs_angle_deg 28.65
OVERRUN_FAULT_COUNT = 20  # config rt.overrun_fault_count within rt.overrun_window_s (1 s)
DRIVE_OFF_STATES = ("fault", "stopped", "commissioning", "start-up")
# The daemon's own time (its period count, late ticks' caught-up periods included), which
# states.csv and faults.json use; the operator's resets.csv sim_s counts ticks only.
ACCEPTED_RE = re.compile(r"t=([0-9.]+) s fault reset: accepted")
FAULT_RE = re.compile(r"error: t=[0-9.]+ s fault: ")
OVERRUN_RE = re.compile(r"t=([0-9.]+) s overrun: tick (\d+) period")


class Trace:
    """t, w, cart_vel of every row (arrays: an hour is 3.6 million rows), peak and non-finite."""

    def __init__(self, path):
        self.t, self.w, self.v, self.theta = array("d"), array("d"), array("d"), array("d")
        self.rows = self.nonfinite = 0
        self.peak, self.peak_t = 0.0, 0.0
        with open(path) as f:
            header = f.readline().strip().split(",")
            it, iw, iv = header.index("t"), header.index("w"), header.index("cart_vel")
            ith = header.index("theta")
            for line in f:
                values = [float(x) for x in line.split(",")]
                self.rows += 1
                bad = sum(1 for x in values if not math.isfinite(x))
                if bad:
                    self.nonfinite += bad
                    continue
                t, v = values[it], values[iv]
                self.t.append(t)
                self.w.append(values[iw])
                self.v.append(v)
                self.theta.append(values[ith])
                if abs(v) > self.peak:
                    self.peak, self.peak_t = abs(v), t

    def index(self, t_s):
        return bisect.bisect_left(self.t, t_s)

    def first(self, t_s, until_s, pred):
        """The first time in [t_s, until_s] whose row satisfies pred(k), else None."""
        for k in range(self.index(t_s), len(self.t)):
            if self.t[k] > until_s:
                return None
            if pred(k):
                return self.t[k]
        return None


class States:
    def __init__(self, path):
        self.rows = [dict(r, t=float(r["t"])) for r in csv.DictReader(open(path))]
        for r in self.rows:
            for k in ("degraded", "buttons_lost", "inclinometer_failed"):
                r[k] = r[k] == "1"
        self.times = [r["t"] for r in self.rows]

    def at(self, t_s):
        k = bisect.bisect_right(self.times, t_s) - 1
        return self.rows[max(k, 0)]

    def first(self, t_s, until_s, pred):
        """The first change in [t_s, until_s] to a state satisfying pred, or the state at t_s."""
        if pred(self.at(t_s)):
            return t_s
        for r in self.rows[bisect.bisect_right(self.times, t_s):]:
            if r["t"] > until_s:
                return None
            if pred(r):
                return r["t"]
        return None


def scenario_presses(path):
    """(press_s, release_s) of the scenario's buttons, without a YAML library: the soak writes
    one press per line as `- {direction: forward, press_s: 1.0, release_s: 2.0}`."""
    presses = []
    if not os.path.exists(path):
        return presses
    for line in open(path):
        p = re.search(r"press_s:\s*([0-9.eE+-]+)", line)
        q = re.search(r"release_s:\s*([0-9.eE+-]+)", line)
        if p and q:
            presses.append((float(p.group(1)), float(q.group(1))))
    return presses


def main():
    # soak_judge.py DIR [--overrun-bursts invariant|report]
    args = sys.argv[1:]
    out = args[0]
    bursts_judged = True
    if len(args) == 3 and args[1] == "--overrun-bursts" and args[2] in ("invariant", "report"):
        bursts_judged = args[2] == "invariant"
    elif len(args) != 1:
        sys.exit("usage: soak_judge.py DIR [--overrun-bursts invariant|report]")
    failures = []
    machine = []  # what the machine did that the daemon's code did not (reported, not judged)
    plan = json.load(open(out + "/faults.json"))
    faults = plan["faults"]
    status = int(open(out + "/exit_status").read()) if os.path.exists(out + "/exit_status") else -1
    trace = Trace(out + "/trace.csv")
    states = States(out + "/states.csv")
    resets = list(csv.DictReader(open(out + "/resets.csv")))
    log = open(out + "/daemon.log", errors="replace").read().splitlines()
    end_s = trace.t[-1] if trace.t else 0.0
    # The speed limit holds while the daemon drives the cart; in fault, stopped and while the
    # drive is enabled again after a reset (commissioning) the drive is off and nothing holds
    # the cart against the scenario's pushes (its peak there is reported).
    peak, peak_t, peak_off, peak_off_t = 0.0, 0.0, 0.0, 0.0
    j = 0
    for k in range(len(trace.t)):
        while j + 1 < len(states.times) and states.times[j + 1] <= trace.t[k]:
            j += 1
        v = abs(trace.v[k])
        if states.rows[j]["state"] in DRIVE_OFF_STATES:
            if v > peak_off:
                peak_off, peak_off_t = v, trace.t[k]
        elif v > peak:
            peak, peak_t = v, trace.t[k]
    if peak > LIMIT_MPS + MARGIN_MPS:
        failures.append("cart speed %.3f m/s at %.3f s beyond %.1f + %.1f m/s"
                        % (peak, peak_t, LIMIT_MPS, MARGIN_MPS))
    if trace.nonfinite:
        failures.append("%d non-finite values in the trace" % trace.nonfinite)

    # Each fault against its row.
    worst = {}
    counts = {}
    judged = {}
    notes = []  # (fault, why not judged, where)
    frozen_after = []  # frozen: detection after the freeze itself
    accepted = [float(m.group(1)) for m in (ACCEPTED_RE.search(l) for l in log) if m]
    presses_s = scenario_presses(out + "/scenario.yaml")
    fault_windows = []  # (from, to): the supervisor may be in fault
    for f in faults:
        key = (f["node"], f["kind"])
        name = "%s %s" % key
        counts[name] = counts.get(name, 0) + 1
        at = f["at_s"]
        until = f.get("until_s", at)
        if at > end_s:
            continue
        bound = REACTION_BOUND_S[key]
        where = "%s at %.3f s" % (name, at)
        reaction = None
        if f["node"] == "io":
            before = states.at(at - 1e-4)
            last_reset = max((r for r in accepted if r <= at), default=None)
            held_through_reset = last_reset is not None and any(
                p <= last_reset and at <= q for p, q in presses_s)
            if before["buttons_lost"]:
                notes.append((name, "buttons already read released (not re-armed)", where))
            elif held_through_reset:
                # A button held through a fault reset counts only after both were seen released
                # (FaultMonitor: not armed), so the buttons already read released.
                notes.append((name, "buttons not armed (a button held through the reset)", where))
            else:
                t = states.first(at, until + 1.0, lambda r: r["buttons_lost"])
                reaction = t - at if t is not None else math.inf
                k = trace.index(at)
                if k < len(trace.t) and trace.w[k] != 0.0:
                    t0 = trace.first(at, until + 1.0, lambda j: trace.w[j] == 0.0)
                    reaction = max(reaction, t0 - at if t0 is not None else math.inf)
        elif f["node"] == "inclinometer":
            if states.at(at - 1e-4)["inclinometer_failed"]:
                notes.append((name, "inclinometer latch already set", where))
            elif f["kind"] == "frozen":
                # When the rule can see it: unchanged 0.2 s and the cart's speed changed enough.
                k0 = trace.index(at)
                lo = hi = trace.v[k0] if k0 < len(trace.v) else 0.0
                visible = None
                for k in range(k0, len(trace.t)):
                    if trace.t[k] > until:
                        break
                    lo, hi = min(lo, trace.v[k]), max(hi, trace.v[k])
                    if hi - lo >= FROZEN_CHANGE_MPS and trace.t[k] >= at + FROZEN_AFTER_S:
                        visible = trace.t[k]
                        break
                t = states.first(at, until + bound, lambda r: r["inclinometer_failed"])
                if visible is None:
                    notes.append((name, "cart speed steady while frozen (%s)"
                                  % ("undetected" if t is None else "detected anyway"), where))
                else:
                    reaction = (t - visible) if t is not None else math.inf
                    if t is not None:
                        frozen_after.append(t - at)
            else:
                t = states.first(at, until + 1.0, lambda r: r["inclinometer_failed"])
                reaction = t - at if t is not None else math.inf
            # Degraded motion continues: no fault and no stop from it.
            t = None
            if states.at(at)["state"] not in ("fault", "stopping", "stopped"):
                t = states.first(at, until + 1.0, lambda r: r["state"] in ("fault", "stopping"))
            if t is not None:
                failures.append("%s: the supervisor went to '%s' at %.3f s (degraded motion should"
                                " continue)" % (where, states.at(t)["state"], t))
        elif states.at(at)["state"] == "fault":
            notes.append((name, "the supervisor already in fault", where))
            fault_windows.append((at, until + 1.0))
        else:  # drive: a latched fault, the cart at rest, the operator's reset, out of fault
            t = states.first(at, until + 1.0, lambda r: r["state"] == "fault")
            reaction = t - at if t is not None else math.inf
            if t is not None:
                rest = trace.first(t, t + REST_BOUND_S + 1.0, lambda j: abs(trace.v[j]) < REST_MPS)
                if rest is None or rest - t > REST_BOUND_S:
                    failures.append("%s: the cart not at rest (< %.2f m/s) within %.0f s of the "
                                    "fault" % (where, REST_MPS, REST_BOUND_S))
                reset = next((r for r in accepted if r >= until), None)
                if reset is None or reset > until + RESET_ACCEPTED_WITHIN_S:
                    answers = [r["answer"] for r in resets if until <= float(r["sim_s"])
                               <= until + RESET_ACCEPTED_WITHIN_S]
                    if until + RESET_ACCEPTED_WITHIN_S < end_s:
                        failures.append("%s: no fault reset accepted within %.0f s of its end "
                                        "(answers: %s)" % (where, RESET_ACCEPTED_WITHIN_S,
                                                           "; ".join(answers[:3]) or "none"))
                    fault_windows.append((at, math.inf))
                else:
                    fault_windows.append((at, reset + OUT_OF_FAULT_S))
                    left = states.first(reset, reset + OUT_OF_FAULT_S,
                                        lambda r: r["state"] != "fault")
                    if left is None:
                        failures.append("%s: still in fault %.0f s after the reset accepted at "
                                        "%.3f s" % (where, OUT_OF_FAULT_S, reset))
            else:
                fault_windows.append((at, until + 1.0))
        if reaction is not None:
            judged[name] = judged.get(name, 0) + 1
            worst[name] = max(worst.get(name, 0.0), reaction)
            if reaction > bound:
                failures.append("%s: reaction %.3f s beyond its bound %.3f s"
                                % (where, reaction, bound))

    # The latches rise only inside an injected fault of their node (from its start to its end
    # and the bound); a rise elsewhere is a failure, unless the loop had just stalled for longer
    # than the latch's stale timeout: in lockstep the simulated devices send only on a SYNC, so a
    # stalled loop finds its newest frame as old as the stall (crane-sim's artefact; on the bus a
    # real device sends on while the loop stalls). Counted and reported.
    stalls = []  # (loop time, periods late): the simulated time lags the loop by their sum
    for l in log:
        m = OVERRUN_RE.search(l)
        if m:
            stalls.append((float(m.group(1)), int(m.group(2))))
    period_s = 0.001
    # Without the late-tick catch-up (rt.catch_up_late_ticks: false) a late tick stepped the
    # plant once for the n periods it missed, and the simulated time lags the loop's by their
    # sum; with it (the daemon's summary counts caught-up periods) both are the period count.
    caught_up = any(re.search(r"they caught up [1-9]", l) for l in log)
    sim_of_stall, lag = [], 0.0
    for loop_t, n in stalls:
        if not caught_up:
            lag += n * period_s
        sim_of_stall.append((loop_t - lag, n))

    def stall_at(sim_t, at_least_s):
        # a stall a tick or a few short of the timeout still ages the frame beyond it
        return any(abs(st - sim_t) <= 0.01 and n * period_s >= at_least_s - 0.005
                   for st, n in sim_of_stall)

    artefacts = []
    trace_theta = trace.theta
    for flag, node, stale_s in (("inclinometer_failed", "inclinometer", 0.02),
                                ("buttons_lost", "io", 0.1)):
        windows = [(f["at_s"], f.get("until_s", f["at_s"]) + 0.5) for f in faults
                   if f["node"] == node]
        for i, r in enumerate(states.rows):
            if not r[flag] or (i > 0 and states.rows[i - 1][flag]):
                continue
            if any(a <= r["t"] <= b for a, b in windows):
                continue
            k = trace.index(r["t"])
            if node == "inclinometer" and any(abs(trace_theta[j]) > MAX_ABS_ANGLE_RAD
                                              for j in range(max(k - 50, 0), min(k + 5, len(trace_theta)))):
                artefacts.append("inclinometer_failed at %.3f s: the true sway beyond the sensor "
                                 "range (a push on the free cart in fault)" % r["t"])
            elif stall_at(r["t"], stale_s):
                artefacts.append("%s at %.3f s after a loop stall over %.0f ms" %
                                 (flag, r["t"], stale_s * 1e3))
            else:
                failures.append("%s set at %.3f s with no %s fault injected" % (flag, r["t"], node))

    # The supervisor in fault only inside a drive fault's window; out of fault at the end.
    entered = [r["t"] for i, r in enumerate(states.rows) if r["state"] == "fault"
               and (i == 0 or states.rows[i - 1]["state"] != "fault")]
    for t in entered:
        if not any(a <= t <= b for a, b in fault_windows):
            k = trace.index(t)
            prev = states.at(t - 1e-4)["state"]
            if (prev in DRIVE_OFF_STATES and k < len(trace.v)
                    and abs(trace.v[k]) > LIMIT_MPS + MARGIN_MPS):
                artefacts.append("over-speed fault at %.3f s: a push on the free cart (%s, "
                                 "%.2f m/s)" % (t, prev, abs(trace.v[k])))
                continue
            if stall_at(t, 0.25):
                artefacts.append("fault at %.3f s after a loop stall over 250 ms" % t)
                continue
            failures.append("supervisor fault at %.3f s with no drive fault injected before it"
                            % t)
    if states.rows and states.rows[-1]["state"] == "fault":
        failures.append("the run ended in fault")
    fault_lines = [l.strip() for l in log if FAULT_RE.search(l)]
    overrun_fault = [l for l in fault_lines if "too many loop overruns" in l]
    if overrun_fault:
        failures.append("the daemon's overrun fault: " + overrun_fault[0])
    # antiswayd-sim does not fault on overruns (its plant waits for each SYNC): the rule
    # (rt.overrun_fault_count 20 within rt.overrun_window_s 1 s) applied to its log lines
    # ("t=12.138 s overrun: tick 1 period(s) late") says whether antiswayd would have faulted.
    overrun_t = [float(m.group(1)) for m in
                 (OVERRUN_RE.search(l) for l in log) if m]
    burst, burst_t = 0, 0.0
    for i in range(len(overrun_t)):
        j = bisect.bisect_right(overrun_t, overrun_t[i] + 1.0)
        if j - i > burst:
            burst, burst_t = j - i, overrun_t[i]
    if burst >= OVERRUN_FAULT_COUNT:
        text = ("%d overruns within 1 s from %.3f s: antiswayd's overrun fault would fire"
                % (burst, burst_t))
        # A machine that does not hold the cycle is the machine's, not the code's: on a shared
        # CI machine that is reported (--overrun-bursts report); a soak on the crane's PC, or
        # the 60-minute run on an idle machine, judges it.
        if bursts_judged:
            failures.append(text)
        else:
            machine.append(text + " (the machine did not hold the 1 kHz cycle; antiswayd's "
                           "fault would be its right answer there; reported, not judged: "
                           "--overrun-bursts report)")
    if status != 0:
        failures.append("antiswayd-sim exited %d" % status)

    # RSS: growth over the run's second half.
    rss = [(float(r["wall_s"]), int(r["rss_kb"])) for r in csv.DictReader(open(out + "/rss.csv"))]
    rss_note = "no samples"
    rss_loop = [(float(r["wall_s"]), int(r["rss_kb"])) for r in csv.DictReader(open(out + "/rss.csv"))
                if float(r["sim_s"]) > 1.0]
    if len(rss) >= 4 and rss_loop:
        rss0 = rss_loop[0]
        half = rss[-1][0] / 2.0
        mid = next(kb for w, kb in rss if w >= half)
        growth = rss[-1][1] - mid
        rss_peak = max(kb for _, kb in rss)
        rss_note = ("RSS %.1f MiB once the loop ran, %.1f MiB at half time, %.1f MiB last, peak %.1f "
                    "MiB: %+.2f MiB over the second half (bound %.1f MiB)"
                    % (rss0[1] / 1024, mid / 1024, rss[-1][1] / 1024, rss_peak / 1024,
                       growth / 1024, RSS_GROWTH_BOUND_KB / 1024))
        if growth > RSS_GROWTH_BOUND_KB:
            failures.append("RSS grew by %.2f MiB over the run's second half" % (growth / 1024))
    else:
        failures.append("too few RSS samples (%d)" % len(rss))

    stats = json.load(open(out + "/loop_stats.json"))
    minutes = plan["duration_s"] / 60.0
    overruns = stats.get("overruns", 0)
    if overruns > OVERRUNS_PER_MINUTE * minutes:
        failures.append("%d loop overruns: more than %d a minute" % (overruns, OVERRUNS_PER_MINUTE))
    lat = stats.get("wakeup_latency_ns", {})
    presses = plan["presses"]
    report = [
        "soak report (%s, seed %d, %.1f min)" % (out, plan["seed"], minutes),
        "  %d presses, %d pushes; %d trace rows (%.0f s), peak cart speed %.3f m/s at %.1f s "
        "(limit + margin %.1f m/s; in fault, the drive off: %.3f m/s), non-finite values %d"
        % (presses, plan["pushes"], trace.rows, end_s, peak, peak_t,
           LIMIT_MPS + MARGIN_MPS, peak_off, trace.nonfinite),
        "  faults (drawn / judged / worst reaction / bound):",
    ]
    for key, bound in REACTION_BOUND_S.items():
        name = "%s %s" % key
        if name in counts:
            report.append("    %-24s %3d / %3d / %s / %.3f s"
                          % (name, counts[name], judged.get(name, 0),
                             "%.3f s" % worst[name] if name in worst else "-", bound))
    report += [
        "  fault resets: %d sent, %d accepted; supervisor faults entered %d (log lines %d)"
        % (len(resets), len(accepted), len(entered), len(fault_lines)),
        "  loop: %d ticks, %d overruns (%.1f a minute, bound %d; at most %d within 1 s, the "
        "overrun fault at %d); wake-up latency p99 %.3f ms, p99.9 %.3f ms, max %.3f ms"
        % (stats.get("ticks", 0), overruns, overruns / minutes if minutes else 0,
           OVERRUNS_PER_MINUTE, burst, OVERRUN_FAULT_COUNT, lat.get("p99", 0) * 1e-6,
           lat.get("p99_9", 0) * 1e-6, lat.get("max", 0) * 1e-6),
        "  " + rss_note,
        "  exit status %d" % status,
    ]
    report.append("  latches explained by a loop stall (lockstep artefact) or a real swing: %d%s"
                  % (len(artefacts), (": " + "; ".join(artefacts)) if artefacts else ""))
    why = {}
    for name, reason, where in notes:
        why.setdefault((name, reason), []).append(where.split(" at ")[1])
    for (name, reason), whens in sorted(why.items()):
        report.append("  not judged: %d %s: %s (%s%s)" % (len(whens), name, reason,
                                                         ", ".join(whens[:3]),
                                                         ", ..." if len(whens) > 3 else ""))
    if frozen_after:
        report.append("  inclinometer frozen: detected %.3f-%.3f s after the freeze (the rule "
                      "needs 0.2 s unchanged and a 0.1 m/s speed change)"
                      % (min(frozen_after), max(frozen_after)))
    for m in machine:
        report.append("  machine: " + m)
    print("\n".join(report))
    text = "\n".join(report) + "\n"
    if failures:
        text += "FAILED:\n  " + "\n  ".join(failures) + "\n"
        print("soak: FAILED:\n  " + "\n  ".join(failures))
        print("soak: FAILED, %d invariant(s) broken, the first: %s" % (len(failures), failures[0]))
    else:
        print("soak: every invariant held")
    open(out + "/report.txt", "w").write(text)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
