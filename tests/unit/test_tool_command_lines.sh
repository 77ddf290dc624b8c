#!/usr/bin/env bash
# The command lines of the perf tools and vcan-calibrate (CLI11), run without doing any work:
# --help lists every option of the table below and exits 0, --version prints "NAME VERSION" and
# exits 0, and a usage error (unknown option, missing or bad value) exits 2 naming the option.
# usage: test_tool_command_lines.sh VERSION NAME=PATH...
set -uo pipefail
version=$1
shift
declare -A path
for arg in "$@"; do path[${arg%%=*}]=${arg#*=}; done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; cat "$work/out" "$work/err"; failures=$((failures + 1)); }
# expect STATUS PATTERN NAME ARGS...: the exit status and a line of stdout or stderr.
expect() {
  local want=$1 pattern=$2 name=$3
  shift 3
  "${path[$name]}" "$@" >"$work/out" 2>"$work/err"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    fail "$name $* exited $got, not $want"
  elif ! grep -qE -- "$pattern" "$work/out" "$work/err"; then
    fail "$name $*: no '$pattern' in the output"
  fi
}
# The option table: every option each program had before CLI11, with --help and --version.
declare -A options=(
  [perf_scaling]="--csv"
  [perf_robustness_sweep]="--threads --csv"
  [perf_solve_distribution]="--runs --csv --no-rt --no-ipopt"
  [vcan-calibrate]="--out --seconds --cycles-ms"
)
for name in "${!options[@]}"; do
  for option in ${options[$name]} --help --version; do expect 0 "^ +(-[a-z],)?$option( |$)" "$name" --help; done
  expect 0 "^$name $version\$" "$name" --version
  expect 2 '--bogus' "$name" --bogus
done
expect 2 '--csv' perf_scaling --csv
expect 2 '--threads' perf_robustness_sweep --threads 0
expect 2 '--threads' perf_robustness_sweep --threads two
expect 2 '--runs' perf_solve_distribution --runs 0
expect 2 '--runs' perf_solve_distribution --no-rt --runs -3
expect 2 '--seconds' vcan-calibrate --seconds -1
expect 2 '--cycles-ms' vcan-calibrate --cycles-ms 1,x,5
[ "$failures" -eq 0 ] && echo "test_tool_command_lines: every case as expected"
exit "$failures"
