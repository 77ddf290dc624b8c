#!/usr/bin/python3
"""Print a Markdown table of the metrics.json of several scenario runs, one column per scheme.

Usage: /usr/bin/python3 tools/metrics_table.py [--label NAME ...] RUN_DIR [RUN_DIR ...]

Rows are the metric keys crane-scenario writes (in its order), then any other keys found. A metric a
run lacks, or that is null (e.g. MPC solve times of the pid scheme), shows as "–".
"""

import argparse
import math
import os
import sys

sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scenario_io  # noqa: E402


def format_value(value):
    if value is None:
        return "–"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    if not math.isfinite(value):
        return str(value)
    if value == 0:
        return "0"
    magnitude = abs(value)
    if magnitude >= 1000:
        return f"{value:.0f}"
    if magnitude >= 0.01:
        return f"{value:.3g}" if magnitude < 100 else f"{value:.1f}"
    return f"{value:.2e}"


def markdown_table(names, metrics_list):
    keys = [k for k in scenario_io.METRIC_KEYS if any(k in m for m in metrics_list)]
    for metrics in metrics_list:
        keys += [k for k in metrics if k not in keys]
    lines = ["| metric | " + " | ".join(names) + " |",
             "|---|" + "---:|" * len(names)]
    for key in keys:
        cells = [format_value(m.get(key)) for m in metrics_list]
        lines.append(f"| `{key}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    parser.add_argument("--label", action="append", default=[],
                        help="scheme name for the n-th RUN_DIR (repeat; default: basename)")
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    args = parser.parse_args(argv)
    try:
        names = scenario_io.run_labels(args.run_dirs, args.label)
        metrics_list = [scenario_io.read_metrics(d) for d in args.run_dirs]
    except scenario_io.RunError as e:
        scenario_io.fail(str(e))
    print(markdown_table(names, metrics_list))
    return 0


if __name__ == "__main__":
    sys.exit(main())
