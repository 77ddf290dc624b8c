#!/usr/bin/env python3
"""Daemon loop against cyclictest, from one or more runs of tools/perf/rt_vs_cyclictest.sh.

Each run is a directory holding the daemon's loop_stats.json (antiswayd --out), cyclictest's
histogram output (cyclictest.txt, from -h) and run.env (what the script recorded). Prints one
Markdown section: both wake-up latency distributions side by side with the ratios
daemon/cyclictest, the goals of issue 5, the daemon's tick compute time, page faults and RSS.

Both distributions are read the same way: bins of 1 us by the latency's whole microseconds
(cyclictest's own resolution; the daemon's histogram is 1 us wide below 1 ms and coarser above),
nearest-rank percentiles, each reported as the lower edge of its bin; the max is the exact maximum
cut to whole microseconds.

Usage: rt_compare.py RUN_DIR [RUN_DIR ...] > section.md
"""
import json
import math
import os
import sys

GOAL_P99_RATIO = 1.2
GOAL_MAX_RATIO = 2.0
GOAL_COMPUTE_P99_US = 5.0


class Distribution:
    """Counts per whole microsecond, plus an overflow count above the histogram and the max."""

    def __init__(self, bins, overflow, max_us):
        self.bins = bins  # list of (lower_us, count), ascending
        self.overflow = overflow
        self.max_us = max_us
        self.count = sum(c for _, c in bins) + overflow

    def percentile_us(self, q):
        if self.count == 0:
            return float("nan")
        rank = max(1, math.ceil(q * self.count))
        seen = 0
        for lower, c in self.bins:
            seen += c
            if seen >= rank:
                return min(lower, self.max_us)
        return self.max_us  # in the overflow: only the max is known


def read_env(run_dir):
    env = {}
    path = os.path.join(run_dir, "run.env")
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                if "=" in line:
                    k, v = line.rstrip("\n").split("=", 1)
                    env[k] = v
    return env


def daemon_distribution(histogram):
    bins = []
    overflow = 0
    for lower_ns, upper_ns, count in histogram["bins"]:
        if upper_ns < 0:
            overflow += count
        else:
            bins.append((lower_ns // 1000, count))
    return Distribution(bins, overflow, histogram["max"] // 1000)


def cyclictest_distribution(path):
    bins = []
    overflow = 0
    max_us = None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                if line.startswith("# Max Latencies:"):
                    max_us = int(line.split(":")[1].split()[0])
                elif line.startswith("# Histogram Overflows:"):
                    overflow = int(line.split(":")[1].split()[0])
                continue
            parts = line.split()
            if len(parts) >= 2 and parts[0].isdigit():
                count = int(parts[1])
                if count:
                    bins.append((int(parts[0]), count))
    if max_us is None:
        max_us = bins[-1][0] if bins else 0
    return Distribution(bins, overflow, max_us)


def us(v):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.0f}"


def ratio(a, b):
    if b is None or a is None or b == 0 or math.isnan(a) or math.isnan(b):
        return float("nan")
    return a / b


def fmt_ratio(r):
    return "-" if math.isnan(r) else f"{r:.2f}"


def verdict(value, limit):
    if math.isnan(value):
        return "not measured"
    if value <= limit:
        return f"met ({value:.2f} <= {limit:g})"
    return f"missed by {100.0 * (value / limit - 1.0):.1f} % ({value:.2f} > {limit:g})"


def section(run_dirs):
    out = []
    out.append("## RT loop against cyclictest")
    out.append("")
    out.append(
        "`tools/perf/rt_vs_cyclictest.sh` runs `antiswayd-sim` (antiswayd's real 1 kHz loop, lockstep"
    )
    out.append(
        "with the simulated crane) and `cyclictest` at the same time, at the same SCHED_FIFO priority,"
    )
    out.append(
        "period and CPU, first on an otherwise unloaded machine (the other users of this shared"
    )
    out.append(
        "machine keep running), then with that CPU loaded by `stress-ng --cpu 1`. cyclictest covers"
    )
    out.append(
        "the daemon's whole loop: it is stopped (SIGINT) when the daemon's loop has ended. Wake-up"
    )
    out.append(
        "latency = time the sleep returned minus the deadline, in whole microseconds for both."
    )
    out.append("")
    rows_goal = []
    details = []
    for run_dir in run_dirs:
        env = read_env(run_dir)
        name = env.get("PHASE", os.path.basename(run_dir.rstrip("/")))
        with open(os.path.join(run_dir, "loop_stats.json")) as f:
            stats = json.load(f)
        d = daemon_distribution(stats["wakeup_latency_ns"])
        ct_path = os.path.join(run_dir, "cyclictest.txt")
        c = cyclictest_distribution(ct_path) if os.path.exists(ct_path) else None
        qs = [("p50", 0.5), ("p99", 0.99), ("p99.9", 0.999)]
        dv = [d.percentile_us(q) for _, q in qs] + [d.max_us]
        cv = [c.percentile_us(q) for _, q in qs] + [c.max_us] if c else [None] * 4
        out.append(
            f"### {name}: {env.get('LOAD_DESCRIPTION', '')}".rstrip(": ")
        )
        out.append("")
        ct_text = (f"cyclictest {c.count} cycles ({c.overflow} above its"
                   f" {env.get('HIST_US', '?')} us histogram)" if c else "no cyclictest")
        out.append(
            f"Daemon {d.count} ticks ({stats['overruns']} overruns), {ct_text}; SCHED_FIFO"
            f" {env.get('PRIORITY', '?')}, CPU {env.get('CPU', 'any')},"
            f" period {stats.get('period_ns', 0) / 1000:.0f} us; load average at start"
            f" {env.get('LOADAVG', '?')}."
        )
        notes = []
        if not stats.get("realtime_scheduling", False):
            notes.append("the daemon did NOT get SCHED_FIFO (best-effort)")
        if env.get("CYCLICTEST_RT", "yes") != "yes":
            notes.append("cyclictest did NOT get its priority: " + env.get("CYCLICTEST_RT", ""))
        if notes:
            out.append("")
            out.append("**Warning:** " + "; ".join(notes) + ".")
        out.append("")
        out.append("| wake-up latency (us) | p50 | p99 | p99.9 | max |")
        out.append("|---|---|---|---|---|")
        out.append("| antiswayd loop | " + " | ".join(us(v) for v in dv) + " |")
        rs = [ratio(a, b) for a, b in zip(dv, cv)]
        if c:
            out.append("| cyclictest | " + " | ".join(us(v) for v in cv) + " |")
            out.append("| ratio daemon / cyclictest | " + " | ".join(fmt_ratio(r) for r in rs)
                       + " |")
        out.append("")
        comp = stats["tick_compute_ns"]
        # The daemon's own percentile is the upper edge of its 1 us bin: never under-reported.
        comp_p99_us = comp["p99"] / 1000.0
        under_goal = sum(n for lo, up, n in comp["bins"] if 0 <= up <= GOAL_COMPUTE_P99_US * 1000)
        under_goal_share = under_goal / comp["count"] if comp["count"] else float("nan")
        mem = stats.get("memory", {})
        faults = mem.get("rt_thread_minor_faults_since_settle", -1)
        out.append(
            f"Tick compute (wake-up to end of the tick's work): p50 < {comp['p50'] / 1000:.0f} us,"
            f" p99 < {comp_p99_us:.0f} us, p99.9 < {comp['p99_9'] / 1000:.0f} us,"
            f" max {comp['max'] / 1000:.1f} us; {100.0 * under_goal_share:.2f} % of the ticks under"
            f" {GOAL_COMPUTE_P99_US:g} us."
            f" RT thread minor page faults after tick {mem.get('settle_ticks', '?')}:"
            f" {faults if faults >= 0 else 'not measured'};"
            f" process {mem.get('process_minor_faults', '?')} minor /"
            f" {mem.get('process_major_faults', '?')} major since start;"
            f" RSS {mem.get('rss_bytes', 0) / 2**20:.1f} MiB"
            f" (VmLck {mem.get('locked_bytes', 0) / 2**20:.1f} MiB: locked mappings, including"
            f" reserved address space that is never resident)."
        )
        out.append("")
        rows_goal.append((name, rs[1], rs[3], comp_p99_us, faults, comp["p50"]))
        details.append((name, dv, cv))
    out.append("### Goals (issue 5)")
    out.append("")
    out.append("| run | wake-up p99 ratio <= 1.2 | wake-up max ratio <= 2 | tick compute p99 < 5 us |"
               " no RT-thread page faults after settling |")
    out.append("|---|---|---|---|---|")
    for name, r99, rmax, comp99, faults, _ in rows_goal:
        # The compute p99 is the upper edge of its bin: "< 5 us" holds when that edge is <= 5 us.
        comp = (f"met (< {comp99:.0f} us)" if comp99 <= GOAL_COMPUTE_P99_US
                else f"missed: p99 in [{comp99 - 1:.0f}, {comp99:.0f}) us")
        fault_text = ("met (0)" if faults == 0 else
                      "not measured" if faults < 0 else f"missed ({faults})")
        r99_text = verdict(r99, GOAL_P99_RATIO) if not math.isnan(r99) else "no cyclictest"
        rmax_text = verdict(rmax, GOAL_MAX_RATIO) if not math.isnan(rmax) else "no cyclictest"
        out.append(f"| {name} | {r99_text} | {rmax_text} | {comp} | {fault_text} |")
    out.append("")
    by_name = {row[0]: row for row in rows_goal}
    if "alone" in by_name and "idle" in by_name and by_name["idle"][3] > by_name["alone"][3]:
        out.append(
            f"Sharing its CPU with cyclictest, the daemon's tick compute p99 grows from"
            f" < {by_name['alone'][3]:.0f} us (alone) to < {by_name['idle'][3]:.0f} us (idle run):"
        )
        out.append(
            "most likely cyclictest's timer interrupt and wake-up landing inside some of the"
        )
        out.append(
            "daemon's ticks (and the daemon's in cyclictest's), as often as the two grids' phase"
        )
        out.append("brings them together.")
        out.append("")
    if "idle" in by_name and "loaded" in by_name and by_name["loaded"][5] < by_name["idle"][5]:
        out.append(
            "The tick computes faster on the loaded CPU than on the idle one. The likely reason (not"
        )
        out.append(
            "measured here): an idle virtual CPU halts between ticks, and each tick then starts with"
        )
        out.append(
            "caches, TLB and branch predictors that other work on the host has cooled, while a busy"
        )
        out.append("CPU stays warm; idle=poll on the loop's CPU would test that.")
        out.append("")
    out.append(
        "Both run on the same CPU at the same priority, on fixed absolute CLOCK_MONOTONIC grids:"
    )
    out.append(
        "their phase, which decides how often one's interrupt or work delays the other, is set"
    )
    out.append("by when each started and differs from run to run. cyclictest also holds")
    out.append("`/dev/cpu_dma_latency` at 0 while it runs, for both. Raw data: `loop_stats.json`,")
    out.append("`cyclictest.txt` and `run.env` in each run's directory.")
    return "\n".join(out) + "\n"


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    sys.stdout.write(section(sys.argv[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
