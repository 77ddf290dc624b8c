#!/usr/bin/python3
"""Print the summary at the end of tools/test.sh, read from each stage's ctest output.

Usage: /usr/bin/python3 tools/test_summary.py [--cycle-env FILE]
           (--stage LABEL LOG STATUS | --not-run LABEL REASON)...

  --stage LABEL LOG STATUS   a stage that ran: LOG is its ctest output (as shown on the terminal,
                             e.g. through tee), STATUS the stage's exit status
  --not-run LABEL REASON     a stage that did not run, and why
  --cycle-env FILE           KEY=VALUE lines written by tools/vcan/run-calibrated.sh:
                             ANTISWAY_VCAN_CYCLE_S, ANTISWAY_VCAN_CYCLE_HELD (1, 0 or given),
                             ANTISWAY_VCAN_WAKEUP_P99_S, ANTISWAY_VCAN_WAKEUP_MAX_S; "not measured"
                             when it is missing

Per stage it prints the tests passed, failed and skipped, and by name the tests that needed a rerun
(ctest --repeat until-pass:N: a test that failed and then passed counts as passed, and is listed,
because such a test is a finding, not noise), the failed and the skipped tests; then the cycle the
vcan tests ran at; and last one line with all of it, which starts "test.sh: FAILED:" when a stage's
exit status is not 0, and names what else is wrong (a log that ends early, no tests found). Exit
status 0 (2 on wrong usage): the caller keeps its own.

What is read of ctest's output (ctest 3.25, also with -j and --output-on-failure):
      Start  2: test_flaky
   2/12 Test  #2: test_flaky .......................***Failed    0.02 sec      (first run)
        Test  #2: test_flaky .......................   Passed    0.01 sec      (rerun: no k/N)
  and "***Skipped", "***Timeout", "***Not Run", "***Not Run (Disabled)", "***Exception: ...",
  "***Failed  Required regular expression ...". A result line counts only for a test that is
  running (its "Start" line seen, its result not yet), so a test's own output shown by
  --output-on-failure cannot pass for a result. The "k/N" of the first runs tells how many tests
  ctest meant to run: a log that ends early (e.g. the VM died) is reported as incomplete.
"""

import argparse
import re
import sys

sys.dont_write_bytecode = True  # keep the source tree clean

START_RE = re.compile(r"^\s*Start\s+(\d+): (\S.*?)\s*$")
RESULT_RE = re.compile(
    r"(?:(\d+)/(\d+)\s+)?Test\s+#(\d+): (\S.*?) \.+\s*(\S.*?)\s+\d+(?:\.\d+)? sec\s*$")
ANSI_RE = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")

PASSED, FAILED, SKIPPED = "passed", "failed", "skipped"


def classify(status):
    """(kind, text) of a result line's status, e.g. '***Failed  Error regular ...' -> failed."""
    text = status.lstrip("*").strip()
    if text == "Passed":
        return PASSED, "passed"
    if text.startswith("Not Run (Disabled)"):
        return SKIPPED, "disabled"
    if text.startswith("Skipped"):
        return SKIPPED, "skipped"
    # "Failed  Error regular expression found in output. Regex=[...]" -> "Failed"
    return FAILED, re.split(r"\s{2,}", text)[0]


class Test:
    def __init__(self, number, name):
        self.number = number
        self.name = name
        self.runs = []  # (kind, text) of each run, in order

    @property
    def final(self):
        return self.runs[-1][0] if self.runs else None

    def needed_rerun(self):
        return self.final == PASSED and len(self.runs) > 1

    def run_list(self):
        return ", ".join(f"run {i} {text}" for i, (_, text) in enumerate(self.runs, 1))


class Stage:
    def __init__(self, label, log=None, status=None, reason=None):
        self.label = label
        self.log = log
        self.status = status
        self.reason = reason  # why it did not run (then log and status are None)
        self.tests = {}  # number -> Test, in order of first start
        self.planned = None  # N of ctest's "k/N"
        self.no_tests = False  # "No tests were found!!!"
        self.finished = False  # ctest's "NN% tests passed, ..." line seen
        self.log_error = None

    @property
    def ran(self):
        return self.reason is None

    def parse(self, lines):
        running = set()
        for raw in lines:
            line = ANSI_RE.sub("", raw.replace("\r", "")).rstrip("\n")
            m = START_RE.match(line)
            if m:
                number, name = int(m.group(1)), m.group(2)
                test = self.tests.setdefault(number, Test(number, name))
                if test.name == name:
                    running.add(number)
                continue
            m = RESULT_RE.search(line)
            if m:
                number, name = int(m.group(3)), m.group(4)
                test = self.tests.get(number)
                if number not in running or test is None or test.name != name:
                    continue  # not a test that is running: a test's output that looks like one
                running.discard(number)
                test.runs.append(classify(m.group(5)))
                if m.group(2):
                    self.planned = max(self.planned or 0, int(m.group(2)))
                continue
            if line.strip() == "No tests were found!!!":
                self.no_tests = True
            elif re.match(r"^\d+% tests passed, \d+ tests? failed out of \d+", line):
                self.finished = True

    def read(self):
        try:
            with open(self.log, encoding="utf-8", errors="replace") as f:
                self.parse(f)
        except OSError as e:
            self.log_error = f"cannot read {self.log}: {e.strerror}"

    def of_kind(self, kind):
        return [t for t in self.tests.values() if t.final == kind]

    def reruns(self):
        return [t for t in self.tests.values() if t.needed_rerun()]

    def unfinished(self):
        """Names of tests started without a result, and how many of the planned never started."""
        started = [t.name for t in self.tests.values() if not t.runs]
        with_result = sum(1 for t in self.tests.values() if t.runs)
        not_started = max(0, (self.planned or 0) - with_result - len(started))
        return started, not_started

    def problems(self):
        """What else is wrong with this stage than failed tests, as short phrases."""
        if not self.ran:
            return []
        out = []
        if self.log_error:
            out.append(self.log_error)
        started, not_started = self.unfinished()
        if started or not_started:
            with_result = sum(1 for t in self.tests.values() if t.runs)
            total = with_result + len(started) + not_started
            what = f"results of only {with_result} of {total} tests in the log"
            if started:
                what += f" ({', '.join(started)} started, no result)"
            out.append(what)
        elif self.status != 0 and not self.finished and not self.log_error:
            out.append("ctest's own summary is missing from the log")
        if self.no_tests:
            out.append("no tests found")
        if self.status != 0 and not self.of_kind(FAILED):
            out.append(f"exit status {self.status}")
        return out

    def failed(self):
        """As the caller sees it: the stage's exit status (what tools/test.sh exits with)."""
        return self.ran and self.status != 0


def counts(passed, reruns, failed, skipped, names):
    """'5 passed (1 needed a rerun), 1 failed, 2 skipped'; names: '... rerun: a), 1 failed (b)'."""
    def listed(tests):
        return f" ({', '.join(t.name for t in tests)})" if names and tests else ""
    text = f"{len(passed)} passed"
    if reruns:
        rerun_names = f": {', '.join(t.name for t in reruns)}" if names else ""
        text += f" ({len(reruns)} needed a rerun{rerun_names})"
    text += f", {len(failed)} failed{listed(failed)}, {len(skipped)} skipped{listed(skipped)}"
    return text


def read_env(path):
    values = {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            if line.startswith("export "):
                line = line[len("export "):].lstrip()
            key, sep, value = line.partition("=")
            if sep:
                values[key.strip()] = value.strip().strip("'\"")
    return values


def ms(seconds):
    value = seconds * 1000.0
    return f"{value:.0f} ms" if value >= 100 else f"{value:.3g} ms"


def cycle(path):
    """(detail, short phrase) of the vcan cycle, e.g. ('5 ms (measured wake-up ...)', '5 ms')."""
    if not path:
        return "not measured", "not measured"
    try:
        values = read_env(path)
    except FileNotFoundError:
        return "not measured", "not measured"
    except OSError as e:
        return f"not measured (cannot read {path}: {e.strerror})", "not measured"
    raw = values.get("ANTISWAY_VCAN_CYCLE_S")
    if raw is None:
        return f"not measured ({path} has no ANTISWAY_VCAN_CYCLE_S)", "not measured"
    try:
        short = ms(float(raw))
    except ValueError:
        return f"not measured ({path}: ANTISWAY_VCAN_CYCLE_S={raw} is not a number)", "not measured"
    notes = []
    held = values.get("ANTISWAY_VCAN_CYCLE_HELD")
    if held == "0":
        notes.append("the slowest: no cycle held")
        short += " (no cycle held)"
    elif held == "given":
        notes.append("given in ANTISWAY_VCAN_CYCLE_S, not calibrated")
        short += " (given)"
    elif held not in (None, "1"):
        notes.append(f"ANTISWAY_VCAN_CYCLE_HELD={held}")
    latency = []
    for key, what in (("ANTISWAY_VCAN_WAKEUP_P99_S", "p99"), ("ANTISWAY_VCAN_WAKEUP_MAX_S", "max")):
        if key in values:
            try:
                latency.append(f"{what} {ms(float(values[key]))}")
            except ValueError:
                latency.append(f"{what} {values[key]}?")
    if latency:
        notes.append(f"wake-up latency {', '.join(latency)}")
    notes.append(f"from {path}")
    return f"{ms(float(raw))} ({'; '.join(notes)})", short


def summary(stages, cycle_env):
    out = ["", "=" * 30 + " test.sh summary " + "=" * 30]
    for s in stages:
        if not s.ran:
            out.append(f"{s.label}: not run ({s.reason})")
            continue
        status = f"exit status {s.status}"
        tally = counts(s.of_kind(PASSED), s.reruns(), s.of_kind(FAILED), s.of_kind(SKIPPED), False)
        out.append(f"{s.label}: {tally}; {status}; log {s.log}")
        for t in s.reruns():
            out.append(f"  needed a rerun: {t.name} ({t.run_list()})")
        for t in s.of_kind(FAILED):
            out.append(f"  failed: {t.name} ({t.run_list()})")
        for t in s.of_kind(SKIPPED):
            disabled = " (disabled)" if t.runs[-1][1] == "disabled" else ""
            out.append(f"  skipped: {t.name}{disabled}")
        for p in s.problems():
            if p != status:
                out.append(f"  problem: {p}")
    cycle_detail, cycle_short = cycle(cycle_env)
    out.append(f"vcan cycle: {cycle_detail}")

    ran = [s for s in stages if s.ran]
    passed = [t for s in ran for t in s.of_kind(PASSED)]
    reruns = [t for s in ran for t in s.reruns()]
    failed = [t for s in ran for t in s.of_kind(FAILED)]
    skipped = [t for s in ran for t in s.of_kind(SKIPPED)]
    total = counts(passed, reruns, failed, skipped, True)
    verdict = "FAILED: " if any(s.failed() for s in stages) else ""
    extra = [f"{s.label}: {', '.join(s.problems())}" for s in ran if s.problems()]
    extra += [f"{s.label} not run ({s.reason})" for s in stages if not s.ran]
    line = f"test.sh: {verdict}{total}"
    for e in extra:
        line += f"; {e}"
    out.append(line + f"; vcan cycle {cycle_short}")
    return "\n".join(out)


class StageAction(argparse.Action):
    """Keeps --stage and --not-run in the order given, in one list."""

    def __call__(self, parser, namespace, values, option_string=None):
        stages = getattr(namespace, "stages", None) or []
        if option_string == "--stage":
            label, log, status = values
            try:
                code = int(status)
            except ValueError:
                parser.error(f"--stage {label}: exit status {status!r} is not a number")
            stages.append(Stage(label, log=log, status=code))
        else:
            label, reason = values
            stages.append(Stage(label, reason=reason))
        namespace.stages = stages


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stage", nargs=3, metavar=("LABEL", "LOG", "STATUS"), action=StageAction,
                        dest="stages", help="a stage that ran: its ctest output and exit status")
    parser.add_argument("--not-run", nargs=2, metavar=("LABEL", "REASON"), action=StageAction,
                        dest="stages", help="a stage that did not run, and why")
    parser.add_argument("--cycle-env", metavar="FILE",
                        help="the vcan stage's cycle (tools/vcan/run-calibrated.sh)")
    args = parser.parse_args(argv)
    if not args.stages:
        parser.error("no stage given (--stage or --not-run)")
    for s in args.stages:
        if s.ran:
            s.read()
    print(summary(args.stages, args.cycle_env))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
