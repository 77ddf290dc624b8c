#!/bin/bash
# The performance report of issue 5: builds Release, runs every benchmark (tests/bench/bench_*)
# and the three perf tools, draws the plots, and writes out/perf/report.md with the machine's
# description, and the RT loop against cyclictest (tools/perf/rt_vs_cyclictest.sh, idle and loaded;
# --skip-rt includes the last committed docs/perf/rt_vs_cyclictest.md instead). Shared, noisy
# machines: read the ratios, not the absolute figures.
#
# Usage: tools/perf/report.sh [--build-dir DIR] [--out DIR] [--skip-build] [--skip-rt]
#          [--rt-duration S]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="$ROOT/build/perf-release"
OUT="$ROOT/out/perf"
SKIP_BUILD=0
SKIP_RT=0
RT_DURATION=20
while [ $# -gt 0 ]; do
  case "$1" in
    --build-dir) BUILD="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --skip-build) SKIP_BUILD=1; shift ;;
    --skip-rt) SKIP_RT=1; shift ;;
    --rt-duration) RT_DURATION="$2"; shift 2 ;;
    *) echo "usage: $0 [--build-dir DIR] [--out DIR] [--skip-build] [--skip-rt] [--rt-duration S]" >&2; exit 2 ;;
  esac
done
mkdir -p "$OUT"
PY=/usr/bin/python3
LOAD_AT_START="$(cut -d' ' -f1-3 /proc/loadavg)"
STARTED="$(date -u +%Y-%m-%dT%H:%M:%SZ)"

BENCHES=()
for src in "$ROOT"/tests/bench/bench_*.cpp; do BENCHES+=("$(basename "$src" .cpp)"); done
TOOLS=(perf_solve_distribution perf_scaling perf_robustness_sweep)

if [ "$SKIP_BUILD" -eq 0 ]; then
  HOOK=()
  # Until tools/CMakeLists.txt adds tools/perf itself, include it through a project hook.
  if ! grep -qs 'add_subdirectory(perf)' "$ROOT/tools/CMakeLists.txt"; then
    HOOK_FILE="$(mktemp --suffix=.cmake)"
    trap 'rm -f "$HOOK_FILE"' EXIT
    echo "cmake_language(DEFER CALL include \"$ROOT/tools/perf/CMakeLists.txt\")" > "$HOOK_FILE"
    HOOK=(-DCMAKE_PROJECT_antisway_INCLUDE="$HOOK_FILE")
  fi
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release "${HOOK[@]}" > "$OUT/configure.log"
  cmake --build "$BUILD" --target "${BENCHES[@]}" "${TOOLS[@]}" antiswayd -j"$(nproc)" > "$OUT/build.log"
fi
find_exe() { find "$BUILD" -type f -name "$1" -perm -u+x | head -n1; }

echo "benchmarks..." >&2
JSONS=()
for b in "${BENCHES[@]}"; do
  exe="$(find_exe "$b")"
  [ -n "$exe" ] || { echo "missing $b in $BUILD" >&2; exit 1; }
  echo "  $b" >&2
  "$exe" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
    --benchmark_format=json --benchmark_out="$OUT/$b.json" --benchmark_out_format=json \
    > /dev/null
  JSONS+=("$OUT/$b.json")
done
"$PY" "$ROOT/tools/perf/bench_table.py" "${JSONS[@]}" > "$OUT/benchmarks.md"

echo "solve distribution..." >&2
"$(find_exe perf_solve_distribution)" --csv "$OUT/solve_distribution.csv" > "$OUT/solve_distribution.md"
echo "scaling..." >&2
"$(find_exe perf_scaling)" --csv "$OUT/scaling.csv" > "$OUT/scaling.md"
echo "robustness sweep..." >&2
"$(find_exe perf_robustness_sweep)" --threads 2 --csv "$OUT/sweep.csv" > "$OUT/sweep.md"
"$PY" "$ROOT/tools/perf/plot_scaling.py" "$OUT/scaling.csv" "$OUT/scaling.png"
"$PY" "$ROOT/tools/perf/plot_sweep.py" "$OUT/sweep.csv" "$OUT/sweep_heatmaps.png"
if [ "$SKIP_RT" -eq 0 ] && [ -z "$(find_exe antiswayd)" ]; then
  echo "no antiswayd in $BUILD: the RT section is the committed one (docs/perf/)" >&2
  SKIP_RT=1
fi
if [ "$SKIP_RT" -eq 0 ]; then
  echo "RT loop against cyclictest..." >&2
  "$ROOT/tools/perf/rt_vs_cyclictest.sh" --duration "$RT_DURATION" \
    --antiswayd "$(find_exe antiswayd)" --out "$OUT/rt" --markdown "$OUT/rt_vs_cyclictest.md" \
    > /dev/null
  RT_SECTION="$OUT/rt_vs_cyclictest.md"
else
  RT_SECTION="$ROOT/docs/perf/rt_vs_cyclictest.md"
fi

{
  echo "# Performance report"
  echo
  echo "Written by \`tools/perf/report.sh\` at $STARTED (finished $(date -u +%H:%M:%SZ)),"
  echo "commit \`$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)\`$(git -C "$ROOT" diff --quiet HEAD 2>/dev/null || echo ' plus uncommitted changes')."
  echo
  echo "| machine | |"
  echo "|---|---|"
  echo "| CPU | $(lscpu | sed -n 's/^Model name: *//p' | head -n1) |"
  echo "| cores (online) | $(nproc) |"
  echo "| kernel | $(uname -srm) |"
  echo "| load average at start (1/5/15 min) | $LOAD_AT_START |"
  echo "| compiler | $(c++ --version | head -n1) |"
  echo "| build | Release ($BUILD) |"
  echo
  echo "The machine is shared: absolute times move from run to run, ratios between rows of the"
  echo "same run hold. Benchmarks: median of 3 repetitions, CV = their coefficient of variation."
  echo
  echo "## Benchmarks"
  echo
  cat "$OUT/benchmarks.md"
  echo
  cat "$OUT/solve_distribution.md"
  echo
  cat "$OUT/scaling.md"
  echo
  echo "![cost against problem size](scaling.png)"
  echo
  cat "$OUT/sweep.md"
  echo
  echo "![residual sway heat-maps](sweep_heatmaps.png)"
  echo
  if [ -f "$RT_SECTION" ]; then
    [ "$SKIP_RT" -eq 0 ] || echo "<!-- --skip-rt: the RT section of an earlier run, $RT_SECTION -->"
    cat "$RT_SECTION"
    echo
  fi
  echo "Raw data: \`*.json\` (benchmarks), \`solve_distribution.csv\` (every solve),"
  echo "\`scaling.csv\`, \`sweep.csv\` in this directory."
} > "$OUT/report.md"
echo "wrote $OUT/report.md" >&2
