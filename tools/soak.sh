#!/usr/bin/env bash
# Soak run of the simulated daemon: antiswayd-sim (the daemon's code, real time, crane-sim on the
# in-process bus) for N minutes of random operator patterns, pushes on the cart and outages of the
# I/O module, then the invariants checked over the whole run and a report:
#   - the cart's real speed (crane-sim's plant) never beyond limits.cart_velocity_max_mps +
#     safety.overspeed_margin_mps (1.2 + 0.1 m/s in config/sim/daemon-sim.yaml);
#   - every value of the trace finite (the set-points and the plant);
#   - each I/O-module outage read as released within its row's bound (stale after 100 ms, plus
#     one MPC period and a tick: 0.13 s), i.e. the operator reference back to 0;
#   - the supervisor never in fault (these faults only stop the buttons), the run ending with the
#     controlled stop of its duration (exit 0);
#   - loop overruns and the wake-up latency from loop_stats.json, reported (a loaded machine has
#     some; they are not a failure by themselves).
# Usage: tools/soak.sh [--minutes N] [--seed S] [--out DIR] [--build DIR]
#   (defaults: 2 minutes, seed 1, a temporary directory, build/release). Exit 0 when every
#   invariant held, 1 when one did not (the report says which), 2 for a usage error.
set -euo pipefail
cd "$(dirname "$0")/.."

minutes=2 seed=1 out="" build=build/release
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    -h | --help) sed -n '2,18p' "$0"; exit 0 ;;
    *) echo "soak.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$minutes" in '' | *[!0-9.]*) echo "soak.sh: --minutes needs a number" >&2; exit 2 ;; esac
sim=$build/tools/antiswayd-sim
[ -x "$sim" ] || { echo "soak.sh: $sim is missing (build it first)" >&2; exit 2; }
if [ -z "$out" ]; then
  out=$(mktemp -d /tmp/antisway-soak.XXXXXX)
fi
mkdir -p "$out"
duration_s=$(/usr/bin/python3 -c "print(float('$minutes') * 60.0)")

# The scenario: the paper's plant, the timeline drawn from the seed.
/usr/bin/python3 - "$seed" "$duration_s" config/sim/paper.yaml "$out/scenario.yaml" <<'EOF'
import random, sys
seed, duration, base, path = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3], sys.argv[4]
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
t = 20.0
while t < duration - 20.0:
    faults.append((t, t + rng.uniform(0.2, 2.0)))
    t += rng.uniform(25.0, 60.0)
with open(path, "w") as f:
    f.write(head)
    f.write("scenario:\n  duration_s: %.3f\n  buttons:\n" % duration)
    for d, a, b in presses:
        f.write("    - {direction: %s, press_s: %.3f, release_s: %.3f}\n" % (d, a, b))
    f.write("  disturbances:\n" if pushes else "  disturbances: []\n")
    for a, b, n in pushes:
        f.write("    - {start_s: %.3f, end_s: %.3f, force_n: %.1f}\n" % (a, b, n))
    f.write("\nfaults:\n" if faults else "\nfaults: []\n")
    for a, b in faults:
        f.write("  - {at_s: %.3f, node: io, kind: silent, until_s: %.3f}\n" % (a, b))
print("soak: %d presses, %d pushes, %d I/O-module outages over %.0f s (seed %d)"
      % (len(presses), len(pushes), len(faults), duration, seed))
EOF

echo "soak: antiswayd-sim for $minutes min into $out"
status=0
"$sim" --config config/sim/daemon-sim.yaml --scenario "$out/scenario.yaml" --out "$out" \
  --control-socket "$out/antiswayd-sim.sock" >"$out/daemon.log" 2>&1 || status=$?

/usr/bin/python3 - "$out" "$status" <<'EOF'
import csv, json, math, re, sys
out, status = sys.argv[1], int(sys.argv[2])
limit, margin = 1.2, 0.1
failures = []
rows = list(csv.DictReader(open(out + "/trace.csv")))
peak = 0.0
nonfinite = 0
for r in rows:
    values = [float(v) for v in r.values()]
    nonfinite += sum(1 for v in values if not math.isfinite(v))
    peak = max(peak, abs(float(r["cart_vel"])))
if peak > limit + margin:
    failures.append("cart speed %.3f m/s beyond %.1f + %.1f m/s" % (peak, limit, margin))
if nonfinite:
    failures.append("%d non-finite values in the trace" % nonfinite)
# Each outage: the reference back to 0 within 0.13 s of its start (when a button was held).
scenario = open(out + "/scenario.yaml").read()
outages = [(float(a), float(b)) for a, b in
           re.findall(r"at_s: ([0-9.]+), node: io, kind: silent, until_s: ([0-9.]+)", scenario)]
times = [float(r["t"]) for r in rows]
w = [float(r["w"]) for r in rows]
worst_reaction = 0.0
checked = 0
for a, _ in outages:
    i = next((k for k, t in enumerate(times) if t >= a), None)
    if i is None or w[i] == 0.0:
        continue  # no button held when it began
    checked += 1
    j = next((k for k in range(i, len(times)) if w[k] == 0.0), None)
    reaction = (times[j] - a) if j is not None else float("inf")
    worst_reaction = max(worst_reaction, reaction)
    if reaction > 0.13:
        failures.append("I/O outage at %.3f s: reference 0 only after %.3f s" % (a, reaction))
log = open(out + "/daemon.log", errors="replace").read()
faults = [l for l in log.splitlines() if "-> fault" in l]
if faults:
    failures.append("supervisor fault: " + faults[0].strip())
if status != 0:
    failures.append("antiswayd-sim exited %d" % status)
stats = json.load(open(out + "/loop_stats.json"))
report = [
    "soak report (%s)" % out,
    "  %d rows (%.0f s), peak cart speed %.3f m/s (limit + margin %.1f m/s), non-finite values %d"
    % (len(rows), times[-1] if times else 0.0, peak, limit + margin, nonfinite),
    "  I/O-module outages: %d, %d with a button held, worst reaction %.3f s (bound 0.13 s)"
    % (len(outages), checked, worst_reaction),
    "  loop: %d ticks, %d overruns; wake-up latency p99 %.3f ms, max %.3f ms"
    % (stats.get("ticks", 0), stats.get("overruns", 0),
       stats.get("wakeup_latency_ns", {}).get("p99", 0) * 1e-6,
       stats.get("wakeup_latency_ns", {}).get("max", 0) * 1e-6),
    "  supervisor faults: %d; exit status %d; RSS %.1f MiB at the end (crane-sim's trace of"
    " the whole run is kept in memory, about 100 bytes per tick)"
    % (len(faults), status, stats.get("memory", {}).get("rss_bytes", 0) / 1048576.0),
]
print("\n".join(report))
open(out + "/report.txt", "w").write("\n".join(report) + "\n")
if failures:
    print("soak: FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("soak: every invariant held")
EOF
