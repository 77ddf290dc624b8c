#!/usr/bin/env bash
# Soak run of the simulated daemon: antiswayd-sim (the daemon's code, real time, crane-sim on the
# in-process bus) for N minutes of random operator patterns, pushes on the cart and random faults
# from the README's fault table, with an operator who resets latched faults over the control
# socket (antiswayctl fault-reset), then the invariants checked over the whole run and a report.
#
# The faults drawn (one at a time, 12-30 s apart; bounds from the fault table's rows):
#   io silent 0.2-2 s          buttons read released (buttons_lost) and the reference back to 0
#                              within 0.13 s (stale after 100 ms, one MPC period, a tick); no fault
#   inclinometer silent,       the inclinometer's failed latch within 0.05 s (stale after 20 ms;
#   out_of_range 0.2-3 s       out of range: its next sample), the open-loop fallback drives on
#                              (degraded, no fault); the latch stays until a fault reset
#   inclinometer frozen 1-4 s  the latch within 0.05 s of the moment the rule can see it (value
#                              unchanged 0.2 s while the cart speed changed by 0.1 m/s: judged
#                              once it changed by 0.12 m/s); not required when it never changed
#   drive emcy                 fault within 0.01 s (the EMCY frame)
#   drive silent 0.4-2 s,      fault within 0.05 s (drive feedback lost: no TPDO1 for 20 ms and as
#                              many SYNCs, a tick or more; the heartbeat consumer's 250 ms later)
#   drive disconnected 0.4-2 s (only with --drive-disconnect: the drive's own master-heartbeat
#                              consumer drops it to pre-operational; antiswayd sends it NMT start
#                              when its heartbeat comes back pre-operational, then the reset is
#                              accepted once its PDOs flow)
# A drive fault must bring the cart to rest (below 0.02 m/s) within 3 s; 1 s after the fault's
# end the operator sends fault-reset (again each second while refused, at most 15 s); the
# supervisor must be out of fault within 3 s of an accepted reset. An inclinometer fault is drawn
# only while its latch is clear (after a drive fault's reset, which clears it when healthy).
# Invariants over the whole run:
#   - the cart's real speed (crane-sim's plant) never beyond limits.cart_velocity_max_mps +
#     safety.overspeed_margin_mps (1.2 + 0.1 m/s in config/sim/daemon-sim.yaml);
#   - every value of the trace finite (the set-points and the plant);
#   - each fault reacted to within its row's bound, in the safe state its row names;
#   - the supervisor in fault only between a drive fault and the reset after it, out of fault at
#     the end, the run ending with the controlled stop of its duration (exit 0);
#   - the RSS (VmRSS of antiswayd-sim, sampled every 2 s) grows by at most 2 MiB over the run's
#     second half (the trace is streamed to disk, antiswayd-sim --trace-stream);
#   - loop overruns at most 200 a minute (a shared 2-core machine under a compile load: 94 a
#     minute) and never the daemon's overrun fault (antiswayd-sim does not fault on overruns, so
#     its rule, 20 within 1 s, is applied to the logged overruns);
#   - the inclinometer and button latches set only during a fault of their node; one set right
#     after a loop stall longer than its stale timeout (20 ms, 100 ms) is counted apart: the
#     devices send on SYNC, so a stalled loop finds its newest frame as old as the stall.
# Reactions are timed on the plant's clock: antiswayd-sim's DIR/states.csv (every change of the
# supervisor state and the latches) and DIR/trace.csv against the scenario's fault times.
# Usage: tools/soak.sh [--minutes N] [--seed S] [--out DIR] [--build DIR] [--drive-disconnect]
#                      [--overrun-bursts invariant|report]
#        tools/soak.sh --judge DIR [--overrun-bursts ...]   (judge an earlier run's DIR again)
#   --overrun-bursts report: a burst that would trip antiswayd's overrun fault is reported as the
#   machine's, not judged as an invariant (CI's shared machine: tools/test.sh); the default,
#   invariant, judges it (the 60-minute run on an idle machine, the crane's PC).
#   (defaults: 2 minutes, seed 1, a temporary directory, build/release). Exit 0 when every
#   invariant held, 1 when one did not (the report says which), 2 for a usage error.
set -euo pipefail
cd "$(dirname "$0")/.."

minutes=2 seed=1 out="" build=build/release judge_only="" drive_disconnect=0 bursts=invariant
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --judge) judge_only=$2; shift 2 ;;
    --drive-disconnect) drive_disconnect=1; shift ;;
    --overrun-bursts)
      case "${2:-}" in invariant | report) bursts=$2 ;; *) echo "soak.sh: --overrun-bursts invariant|report" >&2; exit 2 ;; esac
      shift 2 ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "soak.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
judge() { /usr/bin/python3 tools/soak_judge.py "$1" --overrun-bursts "$bursts"; }
if [ -n "$judge_only" ]; then
  judge "$judge_only"
  exit
fi
case "$minutes" in '' | *[!0-9.]*) echo "soak.sh: --minutes needs a number" >&2; exit 2 ;; esac
case "$seed" in '' | *[!0-9]*) echo "soak.sh: --seed needs a whole number" >&2; exit 2 ;; esac
sim=$build/tools/antiswayd-sim
ctl=$build/tools/antiswayctl
for exe in "$sim" "$ctl"; do
  [ -x "$exe" ] || { echo "soak.sh: $exe is missing (build it first)" >&2; exit 2; }
done
if [ -z "$out" ]; then
  out=$(mktemp -d /tmp/antisway-soak.XXXXXX)
fi
mkdir -p "$out"
rm -f "$out"/{trace.csv,states.csv,monitor.csv,resets.csv,loop_stats.json,report.txt}
duration_s=$(/usr/bin/python3 -c "print(float('$minutes') * 60.0)")

# The scenario: the paper's plant, the timeline drawn from the seed; DIR/faults.json lists the
# faults with their bounds for the operator (below) and the judge.
/usr/bin/python3 - "$seed" "$duration_s" config/sim/paper.yaml "$out" "$drive_disconnect" <<'EOF'
import json, random, sys
seed, duration, base, out = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3], sys.argv[4]
with_disconnect = sys.argv[5] == "1"
rng = random.Random(seed)
text = open(base).read()
head = text[: text.index("\nscenario:") + 1]
presses, pushes, faults = [], [], []
t = 1.0
while t < duration - 15.0:
    kind = rng.random()
    direction = rng.choice(["forward", "backward"])
    if kind < 0.4:      # a long press to full speed
        length = rng.uniform(3.0, 8.0)
    elif kind < 0.7:    # jogging taps
        length = rng.uniform(0.2, 0.6)
    else:               # a medium press
        length = rng.uniform(0.8, 2.5)
    presses.append((direction, t, t + length))
    t += length + rng.uniform(0.5, 6.0)
t = 5.0
while t < duration - 15.0:
    pushes.append((t, t + rng.uniform(0.1, 1.5), rng.choice([-1, 1]) * rng.uniform(50.0, 400.0)))
    t += rng.uniform(10.0, 40.0)
# (node, kind, weight, shortest, longest span; None: once)
table = [("io", "silent", 3, 0.2, 2.0),
         ("inclinometer", "silent", 2, 0.2, 3.0),
         ("inclinometer", "out_of_range", 1, 0.2, 3.0),
         ("inclinometer", "frozen", 2, 1.0, 4.0),
         ("drive", "emcy", 2, None, None),
         ("drive", "silent", 1, 0.4, 2.0),
         ("drive", "disconnected", 1 if with_disconnect else 0, 0.4, 2.0)]
inclinometer_latched = False
t = 12.0
while t < duration - 20.0:
    rows = [r for r in table if not (inclinometer_latched and r[0] == "inclinometer")]
    node, kind, _, lo, hi = rng.choices(rows, weights=[r[2] for r in rows])[0]
    f = {"node": node, "kind": kind, "at_s": round(t, 3)}
    if lo is not None:
        f["until_s"] = round(t + rng.uniform(lo, hi), 3)
    if kind == "emcy":
        f["code"] = rng.choice([0x2310, 0x3210, 0x4310, 0x7500])
    if node == "inclinometer":
        inclinometer_latched = True
    if node == "drive":
        inclinometer_latched = False  # the operator's reset clears it
    faults.append(f)
    t = f.get("until_s", t) + rng.uniform(12.0, 30.0)
with open(out + "/scenario.yaml", "w") as f:
    f.write(head)
    f.write("scenario:\n  duration_s: %.3f\n  buttons:\n" % duration)
    for d, a, b in presses:
        f.write("    - {direction: %s, press_s: %.3f, release_s: %.3f}\n" % (d, a, b))
    f.write("  disturbances:\n" if pushes else "  disturbances: []\n")
    for a, b, n in pushes:
        f.write("    - {start_s: %.3f, end_s: %.3f, force_n: %.1f}\n" % (a, b, n))
    f.write("\nfaults:\n" if faults else "\nfaults: []\n")
    for x in faults:
        extra = "".join(", %s: %s" % (k, x[k]) for k in ("until_s", "code") if k in x)
        f.write("  - {at_s: %.3f, node: %s, kind: %s%s}\n" % (x["at_s"], x["node"], x["kind"], extra))
json.dump({"seed": seed, "duration_s": duration, "presses": len(presses), "pushes": len(pushes),
           "faults": faults}, open(out + "/faults.json", "w"), indent=1)
kinds = {}
for x in faults:
    kinds[x["node"] + " " + x["kind"]] = kinds.get(x["node"] + " " + x["kind"], 0) + 1
print("soak: %d presses, %d pushes, %d faults (%s) over %.0f s (seed %d)"
      % (len(presses), len(pushes), len(faults),
         ", ".join("%d %s" % (n, k) for k, n in sorted(kinds.items())), duration, seed))
EOF

echo "soak: antiswayd-sim for $minutes min into $out"
socket=$out/antiswayd-sim.sock
"$sim" --config config/sim/daemon-sim.yaml --scenario "$out/scenario.yaml" --out "$out" \
  --control-socket "$socket" --trace-stream --wait-for-reset >"$out/daemon.log" 2>&1 &
sim_pid=$!
# The operator and the meter beside it: the status every 0.25 s, the RSS every 2 s, a fault reset
# when a latched fault's cause is over; ends when antiswayd-sim does.
/usr/bin/python3 tools/soak_operator.py "$sim_pid" "$ctl" "$socket" "$out" &
operator_pid=$!
status=0
wait "$sim_pid" || status=$?
wait "$operator_pid" || echo "soak: the operator script failed (see $out/operator.log)"
echo "$status" >"$out/exit_status"
judge "$out"
