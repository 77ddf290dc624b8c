#!/usr/bin/env bash
# The main job: builds antisway and runs the paper's section V scenario for all four controller
# schemes against the simulated nonlinear crane, then writes the plots and the metrics table.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/paper}
tools/install-deps.sh
cmake --preset release
cmake --build --preset release
build/release/tools/crane-scenario --config config/paper.yaml --all --plot --out "$out"
echo
cat "$out/comparison.md"
echo
echo "plots: $out/plots/*.png   traces: $out/<scheme>/trace.csv   metrics: $out/<scheme>/metrics.json"
