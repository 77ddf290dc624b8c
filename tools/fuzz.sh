#!/usr/bin/env bash
# Builds the libFuzzer targets (the "fuzz" preset: clang, ASan+UBSan, -fsanitize=fuzzer) and runs
# each for SECONDS (default 10) on a copy of its seed corpus in the build directory; the seeds in
# tests/fuzz/corpus/ are never written. Inputs found on earlier runs stay in the build directory's
# corpus, so repeated or longer runs build on each other. Exits non-zero if any target crashed,
# leaked, timed out or broke an invariant, and prints the input that did it (path and hex).
#
#   tools/fuzz.sh            # CI: 10 s per target
#   tools/fuzz.sh 3600       # the longer run (README): an hour per target
#   FUZZ_TARGETS="fuzz_sdo_client" tools/fuzz.sh 60
#   FUZZ_BUILD_DIR=build/other tools/fuzz.sh   # an already configured build directory
#   FUZZ_RUNS=10000000 tools/fuzz.sh          # the campaign: 10^7 executions per target, one
#                                             # target after the other (no time limit)
#   FUZZ_NICE=19 FUZZ_RUNS=10000000 tools/fuzz.sh   # the same at the lowest CPU priority
#   FUZZ_RUNS=10000000 tools/fuzz.sh 1800     # 10^7 executions or 30 min, whichever comes first
#
# Each target's figures (executions, exec/s, libFuzzer's cov and ft, corpus files, crashes) are
# appended to $build/fuzz-run/summary.txt, one line per target run.
#
# Reproduce a crash: build/fuzz/tests/fuzz/<target> <crash file>
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-10}"
targets="${FUZZ_TARGETS:-fuzz_canopen_frames fuzz_sdo_client fuzz_sdo_server fuzz_config_loader fuzz_control_request fuzz_scenario_file}"
runs="${FUZZ_RUNS:-}"
nice_level="${FUZZ_NICE:-}"
build="${FUZZ_BUILD_DIR:-build/fuzz}"

if [ ! -f "$build/CMakeCache.txt" ]; then
  if [ "$build" = build/fuzz ] && grep -q '"name": *"fuzz"' CMakePresets.json; then
    cmake --preset fuzz
  else
    cmake -S . -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Asan \
      -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link -DANTISWAY_FUZZ=ON
  fi
fi
# shellcheck disable=SC2086  # targets is a word list
cmake --build "$build" --target $targets

# malloc_context_size=0 (a report has no allocation/free stacks; running the reproducer by hand,
# with ASan's defaults, prints them) and a 16 MB quarantine instead of 256 MB: the YAML targets
# spent about half their CPU time recording malloc stacks and faulting in fresh pages behind the
# quarantine (perf, 24 Dec 2026). Every check still runs; replaying the config loader's corpus
# takes 1.5x less CPU time, and its RSS went from 480 to 80 MB.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:malloc_context_size=0:quarantine_size_mb=16}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

failed=0
for target in $targets; do
  binary="$(find "$build" -type f -name "$target" -perm -u+x | head -n 1)"
  if [ -z "$binary" ]; then
    echo "fuzz.sh: $target was not built in $build" >&2
    failed=1
    continue
  fi
  run="$build/fuzz-run/$target"
  mkdir -p "$run/corpus" "$run/artifacts"
  cp -n tests/fuzz/corpus/"$target"/* "$run/corpus/" 2>/dev/null || true
  inputs=("$run/corpus")  # the first directory is the one libFuzzer adds new inputs to
  [ -d "tests/fuzz/regressions/$target" ] && inputs+=("tests/fuzz/regressions/$target")
  if [ -n "$runs" ] && [ -n "${1:-}" ]; then
    limit=(-runs="$runs" -max_total_time="$seconds")
    what="$runs executions or $seconds s"
  elif [ -n "$runs" ]; then
    limit=(-runs="$runs")
    what="$runs executions"
  else
    limit=(-max_total_time="$seconds")
    what="$seconds s"
  fi
  options=("${limit[@]}" -timeout=30 -print_final_stats=1 -artifact_prefix="$run/artifacts/")
  [ -f "tests/fuzz/$target.dict" ] && options+=(-dict="tests/fuzz/$target.dict")
  echo "== $target: $what, corpus $run/corpus"
  rm -f "$run/artifacts/"*
  launcher=()
  [ -n "$nice_level" ] && launcher=(nice -n "$nice_level")
  started=$(date +%s)
  if ! "${launcher[@]}" "$binary" "${options[@]}" "${inputs[@]}" >"$run/log.txt" 2>&1; then
    failed=1
    tail -n 60 "$run/log.txt"
    echo "== $target FAILED; full log $run/log.txt"
  else
    grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb)|^#[0-9]+.*DONE' "$run/log.txt" || true
  fi
  # libFuzzer's last status line ("#N DONE cov: C ft: F corp: K/S exec/s: R ...") and its final
  # stats (-print_final_stats=1, padded: "stat::average_exec_per_sec:     669").
  last="$(grep -E '^#[0-9]+' "$run/log.txt" | tail -n 1 || true)"
  number() { grep -oE "$1: *[0-9]+" | tail -n 1 | grep -oE '[0-9]+$' || echo -; }
  printf '%s runs=%s exec_per_s=%s cov=%s ft=%s corpus_files=%s crashes=%s elapsed_s=%s\n' \
    "$target" "$(number stat::number_of_executed_units <"$run/log.txt")" \
    "$(number stat::average_exec_per_sec <"$run/log.txt")" "$(number cov <<<"$last")" \
    "$(number ft <<<"$last")" "$(find "$run/corpus" -type f | wc -l)" \
    "$(find "$run/artifacts" -type f | wc -l)" "$(($(date +%s) - started))" |
    tee -a "$build/fuzz-run/summary.txt"
  for artifact in "$run/artifacts/"*; do
    [ -f "$artifact" ] || continue
    failed=1
    echo "== $target crash input: $artifact"
    echo "   hex: $(od -An -v -tx1 "$artifact" | tr -d ' \n' | head -c 2000)"
    echo "   reproduce: $binary $artifact"
  done
done
exit "$failed"
