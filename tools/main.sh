#!/usr/bin/env bash
# The main job: builds antisway, then
#  1. runs the daemon, antiswayd, in real time with its threads against the simulated crane
#     (crane-sim on the in-process CAN bus) through the paper's section V scenario: out/daemon/
#     gets trace.csv, metrics.json and the plots;
#  2. runs the same scenario offline for all four controller schemes and antiswayd's tuned MPC-PID
#     (config/tuned.yaml): out/paper/ gets the comparison table and the paper's figures overlaid;
#  3. runs the crane-family suite (config/suite: every case, every scheme, estimator, tuning: auto):
#     out/suite/ gets suite.md, suite.csv, worst_cases.png and the worst cases' traces;
#  4. runs one travel with the hoist lowering during the stop (config/suite/
#     hoist-1t-lower-during-stop.yaml) offline for antisway and zv-pid, each following the measured
#     rope, and zv-pid-fixed (the shaper left on the configured rope): out/hoist/ gets the traces,
#     hoist.csv and the plots with the rope length as a panel;
#  5. runs antiswayd itself with a hoist (config/sim/daemon-sim.yaml plus a hoist section) in real
#     time against crane-sim's hoist, node 4 (config/sim/travel-hoist.yaml: the operator lowers
#     1.5 m -> 2.5 m while the travel ends and stops): out/daemon-hoist/ gets trace.csv,
#     hoist.csv, metrics.json and the plots with the rope length as a panel.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
tools/install-deps.sh
cmake --preset release
cmake --build --preset release

echo "== antiswayd-sim: the daemon's code drives the simulated crane for 15 s in real time"
build/release/tools/antiswayd-sim --config config/sim/daemon-sim.yaml --duration 15 \
  --control-socket "${TMPDIR:-/tmp}/antiswayd-main-$$.sock" --out "$out/daemon"
# The daemon's own scheme (config/sim/daemon-sim.yaml: antisway); loop_stats.json marks it antiswayd's.
/usr/bin/python3 tools/plot_scenario.py --out "$out/daemon" --label antisway "$out/daemon"

echo "== crane-scenario: the five schemes and the tuned MPC-PID, offline"
scenario=build/release/tools/crane-scenario
"$scenario" --config config/paper.yaml --all --out "$out/paper" > "$out/paper.log"
"$scenario" --config config/tuned.yaml --scheme mpc-pid --out "$out/paper/mpc-pid-tuned" >> "$out/paper.log"
runs=("$out/paper/mpc-pid" "$out/paper/mpc" "$out/paper/zv-pid" "$out/paper/pid" "$out/paper/antisway" "$out/paper/mpc-pid-tuned")
/usr/bin/python3 tools/plot_scenario.py --out "$out/paper/plots" "${runs[@]}"
labels=(--label antiswayd --label mpc-pid --label mpc --label zv-pid --label pid --label antisway --label mpc-pid-tuned)
/usr/bin/python3 tools/metrics_table.py "${labels[@]}" "$out/daemon" "${runs[@]}" > "$out/comparison.md"
echo "== crane-scenario --suite: every case of config/suite with every scheme"
"$scenario" --suite config/suite --out "$out/suite"
echo "== crane-scenario: travel and hoist at once (lowering 1 m -> 4 m during the stop)"
hoist_case=config/suite/hoist-1t-lower-during-stop.yaml
for s in antisway zv-pid; do
  "$scenario" --config "$hoist_case" --scheme "$s" --estimator --out "$out/hoist/$s" >> "$out/hoist.log"
done
"$scenario" --config "$hoist_case" --scheme zv-pid --fixed-rope --estimator \
  --out "$out/hoist/zv-pid-fixed" >> "$out/hoist.log"
/usr/bin/python3 tools/plot_scenario.py --out "$out/hoist/plots" --label antisway --label zv-pid \
  --label zv-pid-fixed "$out/hoist/antisway" "$out/hoist/zv-pid" "$out/hoist/zv-pid-fixed" >/dev/null

echo "== antiswayd-sim: the daemon with a hoist, travel and lowering at once, 12 s in real time"
mkdir -p "$out/daemon-hoist"
{ cat config/sim/daemon-sim.yaml; printf '\nhoist:\n  rope_length_max_m: 2.8\n'; } \
  > "$out/daemon-hoist/antiswayd.yaml"
build/release/tools/antiswayd-sim --config "$out/daemon-hoist/antiswayd.yaml" \
  --scenario config/sim/travel-hoist.yaml --duration 12 \
  --control-socket "${TMPDIR:-/tmp}/antiswayd-main-hoist-$$.sock" --out "$out/daemon-hoist" \
  > "$out/daemon-hoist.log" 2>&1
/usr/bin/python3 tools/plot_scenario.py --out "$out/daemon-hoist" --label antisway \
  "$out/daemon-hoist" >/dev/null

echo
cat "$out/comparison.md"
echo
sed -n '/^## Summary over the cases/,/^## Per case/p' "$out/suite/suite.md" | sed '$d'
echo
echo "antiswayd (its default scheme antisway, real time, over the CAN stack): $out/daemon/{trace.csv,metrics.json,*.png}"
echo "offline schemes: $out/paper/<scheme>/{trace.csv,metrics.json}, figures $out/paper/plots/*.png"
echo "travel + hoist: $out/hoist/<scheme>/{trace.csv,hoist.csv,metrics.json}, figures $out/hoist/plots/*.png"
echo "antiswayd with a hoist (real time, over the CAN stack): $out/daemon-hoist/{trace.csv,hoist.csv,metrics.json,*.png}"
echo "crane-family suite: $out/suite/{suite.md,suite.csv,worst_cases.png}" \
  "(README's table: /usr/bin/python3 tools/suite_readme.py --suite $out/suite)"
