#!/usr/bin/python3
"""Markdown tables from Google Benchmark JSON files, with the baseline ratios of issue 5.

Usage: /usr/bin/python3 tools/perf/bench_table.py BENCH_JSON [BENCH_JSON ...]

Expects runs made with --benchmark_repetitions=N --benchmark_report_aggregates_only=true: the
median of the repetitions is shown, with the coefficient of variation as the noise indicator.
Counters (x_realtime, p99_ns, ...) are shown from the median aggregate. A second table divides
pairs that compare (subject / baseline) on the medians of their real times.
"""

import json
import os
import sys

# (subject, baseline, what the ratio says). Names are run names without the aggregate suffix.
PAIRS = [
    ("BM_IpoptSolve", "BM_ActiveSetSolve", "QP solve: Ipopt / active set"),
    ("BM_MpcStepIpopt", "BM_MpcStepActiveSet", "MPC step: Ipopt / active set"),
    ("BM_MpcStepActiveSet", "BM_ActiveSetSolve", "MPC step / its QP solve (active set)"),
    ("BM_Condense", "BM_MpcStepActiveSet", "condensing once / one MPC step"),
    ("BM_Scenario_MpcPid_Ipopt/iterations:3", "BM_Scenario_MpcPid_ActiveSet", "15 s scenario: Ipopt / active set"),
    ("BM_MailboxWrite<StateSnapshot>", "BM_SeqlockWrite<StateSnapshot>",
     "snapshot write: mailbox / seqlock"),
    ("BM_MailboxWriteRead<StateSnapshot>", "BM_SeqlockWriteRead<StateSnapshot>",
     "snapshot write+read: mailbox / seqlock"),
    ("BM_MailboxReadStale<StateSnapshot>", "BM_SeqlockRead<StateSnapshot>",
     "snapshot read, nothing new: mailbox / seqlock"),
    ("BM_MailboxWriteRead<PlanMessage>", "BM_SeqlockWriteRead<PlanMessage>",
     "plan write+read: mailbox / seqlock"),
    ("BM_MailboxReadStale<PlanMessage>", "BM_SeqlockRead<PlanMessage>",
     "plan read, nothing new: mailbox / seqlock"),
    ("BM_MailboxTwoThreads<StateSnapshot>/real_time/threads:2",
     "BM_SeqlockTwoThreads<StateSnapshot>/real_time/threads:2",
     "snapshot, two threads: mailbox / seqlock"),
    ("BM_MailboxTwoThreads<PlanMessage>/real_time/threads:2",
     "BM_SeqlockTwoThreads<PlanMessage>/real_time/threads:2",
     "plan, two threads: mailbox / seqlock"),
    ("BM_PdoEncodeCst", "BM_MemcpyEncodeCst", "RPDO1 CST encode: generic / hand memcpy"),
    ("BM_PdoEncodeCsv", "BM_MemcpyEncodeCsv", "RPDO1 CSV encode: generic / hand memcpy"),
    ("BM_PdoDecodeStatusVelocity", "BM_MemcpyDecodeStatusVelocity",
     "TPDO decode: generic / hand memcpy"),
    ("BM_RtCycleTick", "BM_InprocBusTraffic", "RtCycle tick incl. bus / the bus traffic alone"),
    ("BM_RtCycleTick", "BM_ComposedTick", "RtCycle tick incl. bus / composed compute"),
]

TO_NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


def fmt_time(ns):
    if ns < 1e3:
        return f"{ns:.1f} ns"
    if ns < 1e6:
        return f"{ns / 1e3:.2f} us"
    return f"{ns / 1e6:.2f} ms"


def fmt_counter(v):
    if abs(v) >= 100:
        return f"{v:.0f}"
    return f"{v:.3g}"


def load(paths):
    medians, cvs, order = {}, {}, []
    for path in paths:
        with open(path) as f:
            doc = json.load(f)
        for b in doc.get("benchmarks", []):
            name = b.get("run_name", b["name"])
            agg = b.get("aggregate_name")
            if agg == "median":
                medians[name] = (os.path.basename(path), b)
                if name not in order:
                    order.append(name)
            elif agg == "cv":
                cvs[name] = b
            elif agg is None and name not in medians:
                medians[name] = (os.path.basename(path), b)
                order.append(name)
    return medians, cvs, order


SKIP_KEYS = {"name", "family_index", "per_family_instance_index", "run_name", "run_type",
             "repetitions", "repetition_index", "threads", "iterations", "real_time", "cpu_time",
             "time_unit", "aggregate_name", "aggregate_unit", "error_occurred", "error_message"}


def main(argv):
    if len(argv) < 2:
        sys.stderr.write(__doc__)
        return 2
    medians, cvs, order = load(argv[1:])
    print("| benchmark | real time (median) | CPU time | CV | counters |")
    print("|---|---|---|---|---|")
    real_ns = {}
    for name in order:
        src, b = medians[name]
        unit = TO_NS[b.get("time_unit", "ns")]
        real_ns[name] = b["real_time"] * unit
        cv = cvs.get(name)
        cv_txt = f"{100 * cv['real_time']:.1f} %" if cv else ""
        counters = ", ".join(f"{k} {fmt_counter(v)}" for k, v in b.items()
                             if k not in SKIP_KEYS and isinstance(v, (int, float)))
        if b.get("error_occurred"):
            counters = "ERROR: " + b.get("error_message", "")
        print(f"| `{name}` | {fmt_time(real_ns[name])} | {fmt_time(b['cpu_time'] * unit)} | "
              f"{cv_txt} | {counters} |")
    print()
    print("| comparison | subject | baseline | ratio |")
    print("|---|---|---|---|")
    for subject, baseline, what in PAIRS:
        if subject in real_ns and baseline in real_ns:
            a, b = real_ns[subject], real_ns[baseline]
            print(f"| {what} | {fmt_time(a)} | {fmt_time(b)} | {a / b:.3g}x |")
    if "BM_RtCycleTick" in real_ns and "BM_InprocBusTraffic" in real_ns:
        d = real_ns["BM_RtCycleTick"] - real_ns["BM_InprocBusTraffic"]
        print(f"| RtCycle tick minus its bus traffic (the tick's own work, goal p99 < 5 us) | "
              f"{fmt_time(d)} | | |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
