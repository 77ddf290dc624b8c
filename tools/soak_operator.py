#!/usr/bin/env python3
"""The soak's operator and meter (tools/soak.sh): beside antiswayd-sim while it runs.

Usage: soak_operator.py PID ANTISWAYCTL SOCKET DIR

Every 0.25 s `antiswayctl status --json` (DIR/monitor.csv: the state, the degraded text, the
loop's ticks and overruns); every 2 s the VmRSS of PID from /proc (DIR/rss.csv). A real operator
resets a latched fault once its cause is over: when the supervisor is in fault and a drive fault
of DIR/faults.json ended at least 1 s ago (simulated time: the loop's ticks), `antiswayctl
fault-reset`, again each second while it is refused (DIR/resets.csv, every answer). A fault with no
drive fault behind it is reset too after 5 s (the judge counts it as a failure; the reset keeps the
run going so that the rest of it is still judged). Ends when PID does.
"""
import csv
import json
import os
import subprocess
import sys
import time


def rss_kb(pid):
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def main():
    pid, ctl, sock, out = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
    period_s = 0.001  # config/sim/daemon-sim.yaml: can.sync_period_s, one simulated step a tick
    faults = json.load(open(out + "/faults.json"))["faults"]
    drive_faults = [f for f in faults if f["node"] == "drive"]
    for f in drive_faults:
        f["clear_s"] = f.get("until_s", f["at_s"])
    monitor = csv.writer(open(out + "/monitor.csv", "w", newline=""))
    monitor.writerow(["wall_s", "sim_s", "state", "degraded", "overruns"])
    rss = csv.writer(open(out + "/rss.csv", "w", newline=""))
    rss.writerow(["wall_s", "sim_s", "rss_kb"])
    resets_file = open(out + "/resets.csv", "w", newline="")
    resets = csv.writer(resets_file)
    resets.writerow(["wall_s", "sim_s", "accepted", "answer"])
    start = time.monotonic()
    next_rss = 0.0
    last_try = -1e9
    fault_seen_s = None  # simulated time the current fault was first seen
    sim_s = 0.0
    while os.path.exists("/proc/%d" % pid) and not is_zombie(pid):
        now = time.monotonic() - start
        if now >= next_rss:
            kb = rss_kb(pid)
            if kb is not None:
                rss.writerow(["%.2f" % now, "%.3f" % sim_s, kb])
            next_rss = now + 2.0
        r = subprocess.run([ctl, "--socket", sock, "--timeout", "2", "status", "--json"],
                           capture_output=True, text=True)
        if r.returncode == 0:
            try:
                s = json.loads(r.stdout)
            except ValueError:
                s = None
            if s:
                sim_s = s["loop"]["ticks"] * period_s
                state = s["supervisor"]["state"]
                monitor.writerow(["%.2f" % now, "%.3f" % sim_s, state, s["degraded"],
                                  s["loop"]["overruns"]])
                if state != "fault":
                    fault_seen_s = None
                else:
                    if fault_seen_s is None:
                        fault_seen_s = sim_s
                    due = [f for f in drive_faults
                           if "reset_s" not in f and f["clear_s"] + 1.0 <= sim_s]
                    unexplained = not any("reset_s" not in f and f["at_s"] <= sim_s
                                          for f in drive_faults)
                    if (due or (unexplained and sim_s - fault_seen_s >= 5.0)) and \
                            now - last_try >= 1.0:
                        last_try = now
                        a = subprocess.run([ctl, "--socket", sock, "--timeout", "2",
                                            "fault-reset"], capture_output=True, text=True)
                        answer = (a.stdout + a.stderr).strip().replace("\n", " | ")
                        resets.writerow(["%.2f" % now, "%.3f" % sim_s, int(a.returncode == 0),
                                         answer])
                        resets_file.flush()
                        if a.returncode == 0:
                            for f in drive_faults:
                                if f["at_s"] <= sim_s and "reset_s" not in f:
                                    f["reset_s"] = sim_s
        time.sleep(0.25)


def is_zombie(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split(")")[-1].split()[0] == "Z"
    except OSError:
        return True


if __name__ == "__main__":
    main()
