#!/usr/bin/env bash
# antiswayd commissions and enables an independent CiA 402 drive on vcan0: node-canopen (npm,
# pinned in tests/vcan/peer/package-lock.json) as drive node 1 (tests/vcan/peer/device.js, with
# extra default PDOs: RPDO2..4 carrying the controlword, TPDO3..4 synchronous, all valid), crane-sim
# as the inclinometer (node 2) and the I/O module (node 3), its own drive moved out of the way to
# node 9. Two runs, each with a fresh drive:
#   1. antiswayd --commission-only: exit 0 (all read back as written); then the drive's own
#      dictionary and the SDO requests it saw, against the values written out by hand in
#      peer/check-commissioning.js; the drive never enabled, left pre-operational.
#   2. antiswayd for 3 s of crane time: the drive enabled by RPDO1 (CiA 402 sequence), disabled at
#      the controlled exit.
# Both report the extra PDOs as the drive holds them afterwards. The check 'extra PDOs invalid
# after commissioning' is the target of the commissioning change under way (every PDO it does
# not configure invalidated): reported as TODO until enforced below.
set -euo pipefail
# Set to 1 when commissioning invalidates the PDOs it does not configure (then the check fails
# the test); ANTISWAY_PEER_ENFORCE_EXTRA_PDOS_INVALID overrides it for one run.
enforce_extra_pdos_invalid=${ANTISWAY_PEER_ENFORCE_EXTRA_PDOS_INVALID:-1}

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source_dir=${ANTISWAY_SOURCE_DIR:-$(cd "$here/../.." && pwd)}
binary_dir=${ANTISWAY_BINARY_DIR:?ANTISWAY_BINARY_DIR (the build tree) must be set}
iface=${ANTISWAY_VCAN_IFACE:-vcan0}
# shellcheck source=tests/vcan/peer/peer-env.sh
. "$here/peer/peer-env.sh"

crane_sim=$binary_dir/tools/crane_sim/crane-sim
antiswayd=$binary_dir/daemon/antiswayd
for p in "$crane_sim" "$antiswayd"; do
  [ -x "$p" ] || {
    echo "FAIL: $p not built" >&2
    exit 1
  }
done
work=$(mktemp -d "$binary_dir/peer-drive.XXXXXX")
pids=()
status=0
# shellcheck disable=SC2317 # called by the EXIT trap
cleanup() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  if [ "$status" = 0 ]; then rm -rf "$work"; else echo "logs kept in $work" >&2; fi
}
trap cleanup EXIT

cycle_s=${ANTISWAY_VCAN_CYCLE_S:-0.001}
# crane-sim: the paper's plant stepped at the cycle, its drive on node 9 (no one commissions it,
# so its 0x1006 keeps the file's period), no button presses (the peer drive has no cart to move)
# and no disturbance.
scenario=$work/crane-sim-peer.yaml
sed -e "s/^  period_s: 0\.001 /  period_s: $cycle_s /" -e 's/^nodes: {drive: 1, inclinometer: 2, io: 3}$/nodes: {drive: 9, inclinometer: 2, io: 3}/' \
  -e '/^  buttons:$/,/^  disturbances:$/{/^    - /d}' -e 's/^  buttons:$/  buttons: []/' \
  -e '/^  disturbances:$/,/^faults:/{/^    - /d}' -e 's/^  disturbances:$/  disturbances: []/' \
  "$source_dir/config/sim/paper.yaml" >"$scenario"
for line in '^nodes: {drive: 9, inclinometer: 2, io: 3}$' '^  buttons: \[\]$' '^  disturbances: \[\]$'; do
  grep -q "$line" "$scenario" || {
    echo "FAIL: config/sim/paper.yaml changed shape; cannot derive $scenario from it ($line)" >&2
    exit 1
  }
done

# The daemon: config/sim/daemon-sim.yaml at the calibrated cycle, with the VM's allowances of
# test_vcan_daemon.cpp (staleness, the drive's feedback and heartbeat limits 2 s both ways,
# overruns never fault) and
# SDO answers within 2 s (node under the VM's emulation may take longer than 0.2 s for one).
cycle_us=$(awk -v c="$cycle_s" 'BEGIN { printf "%d", c * 1e6 + 0.5 }')
mpc_s=$(awk -v c="$cycle_s" 'BEGIN { m = int(0.024 / c - 1e-9); if (m * c < 0.024 - 1e-12) m++; if (m < 1) m = 1; printf "%.6f", m * c }')
config=$work/daemon-peer.yaml
{
  sed -e "s/sync_period_s: [0-9.e-]*/sync_period_s: $cycle_s/" \
    -e 's/stale_after_s: [0-9.]*/stale_after_s: 2.0/' -e 's/sdo_timeout_s: [0-9.]*/sdo_timeout_s: 2.0/' \
    -e 's/heartbeat_timeout_ms: [0-9]*/heartbeat_timeout_ms: 2000/' \
    "$source_dir/config/sim/daemon-sim.yaml"
  printf '\npid:\n  period_s: %s\nmpc:\n  period_s: %s\n' "$cycle_s" "$mpc_s"
  printf 'rt:\n  overrun_fault_count: 100000\n  overrun_window_s: 0.001\n'
  printf 'safety:\n  enable_timeout_s: 20.0\n  drive_feedback_stale_s: 2.0\n'
} >"$config"

wait_for_line() { # FILE TEXT SECONDS
  local i
  for ((i = 0; i < $3 * 20; ++i)); do
    grep -q -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}

phases=${ANTISWAY_PEER_PHASES:-commission-only run}
# One drive process for all phases (node's start-up under the VM's emulation takes a minute);
# at each phase's end it checks its own snapshot (peer/check-commissioning.js) and boots afresh.
node "$here/peer/device.js" --interface "$iface" --node 1 --snapshot "$work" \
  --phases "${phases// /,}" --cycle-us "$cycle_us" --master-heartbeat-ms 2000 \
  --enforce-extra-pdos-invalid "$enforce_extra_pdos_invalid" >"$work/drive.log" 2>&1 &
drive_pid=$!
pids+=("$drive_pid")
started=$(date +%s%N)
# One phase: fresh crane-sim, antiswayd with ARGS, then the drive's check of what it saw.
run_phase() {
  local phase=$1
  shift
  local dir=$work/$phase
  mkdir -p "$dir"
  echo "=== $phase: antiswayd $*"
  wait_for_line "$work/drive.log" "peer drive: ready for $phase" 300 || {
    echo "FAIL: $phase: the peer drive did not start" >&2
    cat "$work/drive.log" >&2
    return 1
  }
  echo "peer drive ready after $((($(date +%s%N) - started) / 1000000)) ms"
  "$crane_sim" --interface "$iface" --scenario "$scenario" --lockstep >"$dir/crane-sim.log" 2>&1 &
  local sim_pid=$!
  pids+=("$sim_pid")
  wait_for_line "$dir/crane-sim.log" " on $iface" 60 || {
    echo "FAIL: $phase: crane-sim did not start" >&2
    cat "$dir/crane-sim.log" >&2
    return 1
  }
  local t0 daemon_status=0
  t0=$(date +%s%N)
  timeout 300 "$antiswayd" --config "$config" --control-socket "/dev/shm/antiswayd-peer-$$.sock" \
    "$@" >"$dir/antiswayd.log" 2>&1 || daemon_status=$?
  echo "antiswayd $phase: exit $daemon_status after $((($(date +%s%N) - t0) / 1000000)) ms"
  # At once: the drive watches the daemon's heartbeat and faults 2 s after it stopped.
  kill -USR1 "$drive_pid"
  kill -TERM "$sim_pid"
  wait "$sim_pid" || true
  local ok=1
  if [ "$daemon_status" != 0 ]; then
    echo "FAIL: $phase: antiswayd exited $daemon_status" >&2
    ok=0
  fi
  grep -E 'objects read back|supervisor: |drive statusword' "$dir/antiswayd.log" || true
  wait_for_line "$work/drive.log" "peer drive: $phase status" 300 || {
    echo "FAIL: $phase: the peer drive did not check its snapshot" >&2
    ok=0
  }
  sed -n "/peer drive: ready for $phase/,/peer drive: $phase status/p" "$work/drive.log"
  grep -q "peer drive: $phase status 0" "$work/drive.log" || ok=0
  if [ "$ok" != 1 ]; then
    for f in antiswayd.log crane-sim.log; do
      echo "--- $phase: $f" >&2
      grep -v 'overrun\|MPC plan rejected' "$dir/$f" | tail -n 40 >&2
    done
    return 1
  fi
}

case " $phases " in *" commission-only "*) run_phase commission-only --commission-only || status=1 ;; esac
case " $phases " in *" run "*) run_phase run --duration 3 || status=1 ;; esac
kill -TERM "$drive_pid"
wait "$drive_pid" || true
echo "peer drive test: $((($(date +%s%N) - started) / 1000000)) ms"
exit "$status"
