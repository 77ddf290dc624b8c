#!/bin/bash
# The daemon's RT loop against cyclictest (issue 5, "The RT loop"): antiswayd-sim (antiswayd's real
# 1 kHz loop against the simulated crane) and cyclictest run at the same time, at the same
# SCHED_FIFO priority, period and CPU, first idle, then with that CPU loaded by stress-ng --cpu 1;
# prints both wake-up latency distributions side by side with the ratios daemon/cyclictest,
# against the goals, and writes the Markdown section. A third phase runs the daemon alone (idle,
# no cyclictest): sharing a CPU, each program's timer interrupts and work land in the other's
# ticks now and then, which the daemon's tick compute time shows.
#
# Usage: tools/perf/rt_vs_cyclictest.sh [--duration S] [--antiswayd PATH] [--config FILE]
#          [--out DIR] [--markdown FILE] [--phases "idle loaded alone"]
#   --duration S     seconds of the daemon's scenario per phase (default 20; its controlled stop
#                    adds a few seconds, which cyclictest covers too)
#   --antiswayd PATH default build/release/tools/antiswayd-sim
#   --config FILE    the daemon configuration (default config/sim/daemon-sim.yaml); the loop's
#                    priority and CPU are its rt.loop_priority / rt.loop_cpu (or their defaults in
#                    daemon/config/daemon_config.hpp), and cyclictest gets the same
#   --out DIR        raw data, one directory per phase (default out/perf/rt)
#   --markdown FILE  the section (default docs/perf/rt_vs_cyclictest.md)
# Installs rt-tests and stress-ng when missing. Needs root (or CAP_SYS_NICE and CAP_IPC_LOCK) for
# SCHED_FIFO and mlockall; without them both programs run best-effort and the section says so.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
DURATION=20
ANTISWAYD="$ROOT/build/release/tools/antiswayd-sim"
CONFIG="$ROOT/config/sim/daemon-sim.yaml"
OUT="$ROOT/out/perf/rt"
MARKDOWN="$ROOT/docs/perf/rt_vs_cyclictest.md"
PHASES="idle loaded alone"
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="$2"; shift 2 ;;
    --antiswayd) ANTISWAYD="$2"; shift 2 ;;
    --config) CONFIG="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --markdown) MARKDOWN="$2"; shift 2 ;;
    --phases) PHASES="$2"; shift 2 ;;
    *) sed -n '2,20p' "$0" >&2; exit 2 ;;
  esac
done
[ -x "$ANTISWAYD" ] || { echo "rt_vs_cyclictest: no antiswayd at $ANTISWAYD (build it, or --antiswayd)" >&2; exit 1; }

# --- packages ------------------------------------------------------------------------------------
missing=()
command -v cyclictest > /dev/null || missing+=(rt-tests)
command -v stress-ng > /dev/null || missing+=(stress-ng)
if [ ${#missing[@]} -gt 0 ]; then
  echo "rt_vs_cyclictest: installing ${missing[*]}" >&2
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null
fi

# --- the loop's priority and CPU, from the configuration -------------------------------------------
# Its "rt:" section if it has the key, else the default in daemon_config.hpp.
rt_key() {
  local key="$1" value
  value="$(awk -v key="$key" '
    /^[^[:space:]#]/ { in_rt = ($0 ~ /^rt:/) }
    in_rt && $1 == key ":" { print $2; exit }' "$CONFIG")"
  if [ -z "$value" ]; then
    value="$(sed -n "s/^ *int $key = \(-\?[0-9]*\);.*/\1/p" "$ROOT/daemon/config/daemon_config.hpp" | head -n1)"
  fi
  echo "$value"
}
PRIORITY="$(rt_key loop_priority)"
CPU="$(rt_key loop_cpu)"
[ -n "$PRIORITY" ] || { echo "rt_vs_cyclictest: cannot find rt.loop_priority" >&2; exit 1; }
[ -n "$CPU" ] || CPU=-1
if [ "$CPU" -ge "$(nproc)" ]; then CPU=-1; fi
AFFINITY=()
STRESS_AFFINITY=()
if [ "$CPU" -ge 0 ]; then
  AFFINITY=(-a "$CPU")
  STRESS_AFFINITY=(--taskset "$CPU")
fi
HIST_US=20000  # cyclictest's histogram: 1 us bins up to 20 ms; beyond, only the count and the max

# --- one phase ----------------------------------------------------------------------------------------
STRESS_PID=""
CT_PID=""
DAEMON_PID=""
cleanup() {
  for p in "$CT_PID" "$STRESS_PID" "$DAEMON_PID"; do
    [ -n "$p" ] && kill "$p" 2> /dev/null || true
  done
}
trap cleanup EXIT

run_phase() {
  local phase="$1" dir="$OUT/$1" description
  rm -rf "$dir"
  mkdir -p "$dir"
  if [ "$phase" = loaded ]; then
    description="CPU ${CPU/#-1/any} loaded by stress-ng --cpu 1"
    stress-ng --cpu 1 "${STRESS_AFFINITY[@]}" --timeout "$((DURATION + 120))s" > "$dir/stress-ng.log" 2>&1 &
    STRESS_PID=$!
    sleep 2  # let it reach full load
  elif [ "$phase" = alone ]; then
    description="the daemon alone, no cyclictest, no added load"
  else
    description="no added load"
  fi
  {
    echo "PHASE=$phase"
    echo "LOAD_DESCRIPTION=$description"
    echo "PRIORITY=$PRIORITY"
    echo "CPU=${CPU/#-1/any}"
    echo "HIST_US=$HIST_US"
    echo "DURATION_S=$DURATION"
    echo "LOADAVG=$(cut -d' ' -f1-3 /proc/loadavg)"
    echo "STARTED=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  } > "$dir/run.env"

  echo "rt_vs_cyclictest: $phase: antiswayd-sim --duration $DURATION and cyclictest -p $PRIORITY ${AFFINITY[*]}" >&2
  "$ANTISWAYD" --config "$CONFIG" --duration "$DURATION" \
    --control-socket "${TMPDIR:-/tmp}/antiswayd-rt-$$.sock" --out "$dir/daemon" \
    > "$dir/antiswayd.stdout" 2> "$dir/antiswayd.stderr" &
  DAEMON_PID=$!
  # The same rate (1000 us) and priority; -D is only a bound, the end is the daemon's loop's end.
  if [ "$phase" != alone ]; then
    cyclictest -m -p "$PRIORITY" -i 1000 -t 1 "${AFFINITY[@]}" -D "$((DURATION + 120))" \
      -h "$HIST_US" -q > "$dir/cyclictest.txt" 2> "$dir/cyclictest.stderr" &
    CT_PID=$!
  fi

  # The daemon logs its final state once its loop has ended: then cyclictest stops too.
  while kill -0 "$DAEMON_PID" 2> /dev/null && ! grep -q "final state" "$dir/antiswayd.stderr"; do
    sleep 0.2
  done
  local ct_rc=0 daemon_rc=0
  if [ -n "$CT_PID" ]; then
    kill -INT "$CT_PID" 2> /dev/null || true
    wait "$CT_PID" || ct_rc=$?
    CT_PID=""
  fi
  wait "$DAEMON_PID" || daemon_rc=$?
  DAEMON_PID=""
  if [ -n "$STRESS_PID" ]; then
    kill "$STRESS_PID" 2> /dev/null || true
    wait "$STRESS_PID" 2> /dev/null || true
    STRESS_PID=""
  fi

  # Did cyclictest get its priority? Its warnings, and the policy it ran with, tell.
  local ct_rt=yes
  if [ -f "$dir/cyclictest.stderr" ] && grep -qiE "unable|permission|failed|not permitted|error" "$dir/cyclictest.stderr"; then
    ct_rt="$(tr '\n' ' ' < "$dir/cyclictest.stderr" | cut -c1-200)"
    echo "rt_vs_cyclictest: cyclictest could not get SCHED_FIFO $PRIORITY: $ct_rt" >&2
  fi
  [ "$ct_rc" -eq 0 ] || echo "rt_vs_cyclictest: cyclictest exited with $ct_rc" >&2
  echo "CYCLICTEST_RT=$ct_rt" >> "$dir/run.env"
  if ! grep -q "final state" "$dir/antiswayd.stderr" || [ ! -f "$dir/daemon/loop_stats.json" ]; then
    echo "rt_vs_cyclictest: antiswayd failed (exit $daemon_rc), see $dir/antiswayd.stderr" >&2
    tail -n 5 "$dir/antiswayd.stderr" >&2
    exit 1
  fi
  [ "$daemon_rc" -eq 0 ] || echo "rt_vs_cyclictest: antiswayd exited with $daemon_rc (statistics kept)" >&2
  cp "$dir/daemon/loop_stats.json" "$dir/loop_stats.json"
  grep -E "^(loop|wake-up|tick compute|RT thread)" "$dir/antiswayd.stdout" | sed 's/^/  antiswayd: /' >&2
}

mkdir -p "$OUT"
RUN_DIRS=()
for phase in $PHASES; do
  run_phase "$phase"
  RUN_DIRS+=("$OUT/$phase")
done

{
  echo "<!-- Written by tools/perf/rt_vs_cyclictest.sh at $(date -u +%Y-%m-%dT%H:%M:%SZ),"
  echo "     commit $(git -C "$ROOT" rev-parse --short HEAD 2> /dev/null || echo unknown), ${DURATION} s per phase,"
  echo "     $(lscpu | sed -n 's/^Model name: *//p' | head -n1), $(nproc) CPUs, $(uname -sr). -->"
  /usr/bin/python3 "$ROOT/tools/perf/rt_compare.py" "${RUN_DIRS[@]}"
} > "$OUT/rt_vs_cyclictest.md"
mkdir -p "$(dirname "$MARKDOWN")"
[ "$(realpath -m "$MARKDOWN")" = "$(realpath -m "$OUT/rt_vs_cyclictest.md")" ] || cp "$OUT/rt_vs_cyclictest.md" "$MARKDOWN"
cat "$OUT/rt_vs_cyclictest.md"
echo "rt_vs_cyclictest: wrote $MARKDOWN (raw data in $OUT)" >&2
