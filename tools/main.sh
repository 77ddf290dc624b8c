#!/usr/bin/env bash
# The main job: builds antisway and runs the paper's section V scenario for all four controller
# schemes against the simulated nonlinear crane, plus antisway's tuned MPC-PID (config/tuned.yaml),
# then writes the plots and the metrics table.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/paper}
tools/install-deps.sh
cmake --preset release
cmake --build --preset release
scenario=build/release/tools/crane-scenario
"$scenario" --config config/paper.yaml --all --out "$out"
"$scenario" --config config/tuned.yaml --scheme mpc-pid --out "$out/mpc-pid-tuned"
runs=("$out/mpc-pid" "$out/mpc" "$out/zv-pid" "$out/pid" "$out/mpc-pid-tuned")
/usr/bin/python3 tools/plot_scenario.py --out "$out/plots" "${runs[@]}"
/usr/bin/python3 tools/metrics_table.py "${runs[@]}" > "$out/comparison.md"
echo
cat "$out/comparison.md"
echo
echo "plots: $out/plots/*.png   traces: $out/<scheme>/trace.csv   metrics: $out/<scheme>/metrics.json"
