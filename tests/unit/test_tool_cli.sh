#!/usr/bin/env bash
# crane-sim's and crane-scenario's command lines (CLI11) without a CAN interface: --help and
# --version exit 0, every option the scripts and the vcan tests use is still taken (a run that
# gets past parsing fails only on the missing interface, exit 1), and each usage error exits 2
# naming the option.
set -uo pipefail
sim=$1
scenario=$2
src=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
# expect STATUS PATTERN PROGRAM ARGS...: the exit status and a line of its stdout or stderr.
expect() {
  local want=$1 pattern=$2 prog=$3
  shift 3
  "$prog" "$@" >"$work/out" 2>"$work/err"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL: $(basename "$prog") $* exited $got, not $want"; cat "$work/out" "$work/err"
    failures=$((failures + 1))
  elif ! grep -qE -- "$pattern" "$work/out" "$work/err"; then
    echo "FAIL: $(basename "$prog") $*: no '$pattern' in"; cat "$work/out" "$work/err"
    failures=$((failures + 1))
  fi
}
paper="$src/config/sim/paper.yaml"
expect 0 '--free-run-after-ms' "$sim" --help
expect 0 '^crane-sim [0-9]+\.[0-9]+' "$sim" --version
# Parsed, then the interface is missing: 1, not a usage error.
expect 1 'no-such-can0' "$sim" --interface no-such-can0 --scenario "$paper" --lockstep \
  --duration 2 --trace "$work/plant.csv" --free-run-after-ms 200
expect 1 'no-such-can0' "$sim" --interface no-such-can0 --scenario "$paper" --wall-clock
expect 2 'interface is required' "$sim" --scenario "$paper"
expect 2 'scenario is required' "$sim" --interface vcan0
expect 2 'lockstep excludes --wall-clock' "$sim" --interface vcan0 --scenario "$paper" \
  --lockstep --wall-clock
expect 2 'wall-clock excludes --free-run-after-ms|free-run-after-ms excludes --wall-clock' "$sim" --interface vcan0 --scenario "$paper" \
  --wall-clock --free-run-after-ms 100
expect 2 'free-run-after-ms' "$sim" --interface vcan0 --scenario "$paper" --free-run-after-ms 0
expect 2 'duration' "$sim" --interface vcan0 --scenario "$paper" --duration -1
expect 2 'not expected: --bogus' "$sim" --interface vcan0 --scenario "$paper" --bogus

expect 0 '--suite' "$scenario" --help
expect 0 '^crane-scenario [0-9]+\.[0-9]+' "$scenario" --version
expect 0 'pid ->' "$scenario" --scheme pid --out "$work/pid"
if [ "$(head -1 "$work/pid/trace.csv" 2>/dev/null)" != \
  "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance" ]; then
  echo "FAIL: crane-scenario --scheme pid wrote no trace.csv with the trace header"
  failures=$((failures + 1))
fi
expect 2 'out is required' "$scenario" --scheme pid
expect 2 'one of --scheme, --all or --suite' "$scenario" --out "$work/x"
expect 2 'scheme excludes --all' "$scenario" --scheme pid --all --out "$work/x"
expect 2 'scheme: foo not in' "$scenario" --scheme foo --out "$work/x"
expect 2 'excludes --suite' "$scenario" --suite "$src/config/suite" --estimator --out "$work/x"
expect 2 'config' "$scenario" --out "$work/x" --config
[ "$failures" -eq 0 ] && echo "test_tool_cli: every case as expected"
exit "$failures"
