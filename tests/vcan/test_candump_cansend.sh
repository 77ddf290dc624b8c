#!/usr/bin/env bash
# End-to-end check of the vcan setup: frames sent with cansend on vcan0 reach candump exactly, in
# order. The frames are typical CANopen traffic of this system, written by hand from CiA 301 so the
# expected candump lines are independent of any code in this repository.
set -euo pipefail
iface=${ANTISWAY_VCAN_IFACE:-vcan0}

for tool in candump cansend stdbuf; do
  command -v "$tool" >/dev/null || { echo "FAIL: $tool not found (can-utils/coreutils)" >&2; exit 1; }
done

work=$(mktemp -d)
candump_pid=
cleanup() {
  [ -z "$candump_pid" ] || kill "$candump_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# Probe and end frames use the highest standard ID, which the frames under test never use.
readonly probe=7FF#5052 # "PR"
readonly end=7FF#454E44 # "END"
frames=(
  000#0100           # NMT: start all nodes
  080#               # SYNC, no data
  183#01             # TPDO1 of node 3, one byte
  601#2F60600009000000 # SDO download, 1 byte, to node 1: 0x6060:00 = 9 (cyclic sync velocity)
  581#6060600000000000 # SDO download response from node 1 for 0x6060:00
  701#05             # heartbeat of node 1: operational
  123#R              # remote frame
  12345678#DEADBEEF  # 29-bit identifier
)
# What `candump -L` prints for them, after the timestamp (written out, not derived from $frames).
expected="$iface 000#0100
$iface 080#
$iface 183#01
$iface 601#2F60600009000000
$iface 581#6060600000000000
$iface 701#05
$iface 123#R
$iface 12345678#DEADBEEF
$iface $end"

log=$work/candump.log
stdbuf -oL candump -L "$iface" >"$log" 2>"$work/candump.err" &
candump_pid=$!

# candump binds its socket some time after it starts: probe until it sees a frame.
seen_probe=0
for _ in $(seq 1 200); do
  cansend "$iface" "$probe"
  if grep -q " $iface $probe\$" "$log"; then
    seen_probe=1
    break
  fi
  sleep 0.05
done
if [ "$seen_probe" != 1 ]; then
  echo "FAIL: candump never saw the probe frame on $iface" >&2
  cat "$work/candump.err" >&2
  exit 1
fi

for frame in "${frames[@]}" "$end"; do cansend "$iface" "$frame"; done
for _ in $(seq 1 200); do
  grep -q " $iface $end\$" "$log" && break
  sleep 0.05
done
kill "$candump_pid"
wait "$candump_pid" 2>/dev/null || true
candump_pid=

# Drop the timestamp and the leading probes; what is left must be exactly the frames sent.
actual=$(cut -d' ' -f2- "$log" | awk -v probe="$iface $probe" 'started || $0 != probe { started = 1; print }')
if [ "$actual" != "$expected" ]; then
  echo "FAIL: candump output differs from the frames sent" >&2
  diff <(echo "$expected") <(echo "$actual") >&2 || true
  echo "--- raw candump log:" >&2
  cat "$log" >&2
  exit 1
fi
echo "PASS: candump saw the ${#frames[@]} frames sent with cansend on $iface, in order"
