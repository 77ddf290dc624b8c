#!/usr/bin/env bash
# The main job: builds antisway, then
#  1. runs the daemon, antiswayd, in real time with its threads against the simulated crane
#     (crane-sim on the in-process CAN bus) through the paper's section V scenario: out/daemon/
#     gets trace.csv, metrics.json and the plots;
#  2. runs the same scenario offline for all four controller schemes and antiswayd's tuned MPC-PID
#     (config/tuned.yaml): out/paper/ gets the comparison table and the paper's figures overlaid;
#  3. runs the crane-family suite (config/suite: every case, every scheme, estimator, tuning: auto):
#     out/suite/ gets suite.md, suite.csv, worst_cases.png and the worst cases' traces.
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

echo
cat "$out/comparison.md"
echo
sed -n '/^## Summary over the cases/,/^## Per case/p' "$out/suite/suite.md" | sed '$d'
echo
echo "antiswayd (its default scheme antisway, real time, over the CAN stack): $out/daemon/{trace.csv,metrics.json,*.png}"
echo "offline schemes: $out/paper/<scheme>/{trace.csv,metrics.json}, figures $out/paper/plots/*.png"
echo "crane-family suite: $out/suite/{suite.md,suite.csv,worst_cases.png}" \
  "(README's table: /usr/bin/python3 tools/suite_readme.py --suite $out/suite)"
