#!/usr/bin/env bash
# An independent CANopen master against crane-sim on vcan0: node-canopen (npm, pinned in
# tests/vcan/peer/package-lock.json) reads and writes the simulated drive's objects by SDO
# (expedited, segmented, CiA 301 abort codes), remaps TPDO3 and counts it per SYNC, and walks the
# drive through the CiA 402 states (tests/vcan/peer/master.js; expected values written out by
# hand in peer/checks.js). The peer is installed by tests/vcan/peer/npm-ci.sh (the build runs it on
# the host; the VM has no network).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source_dir=${ANTISWAY_SOURCE_DIR:-$(cd "$here/../.." && pwd)}
binary_dir=${ANTISWAY_BINARY_DIR:?ANTISWAY_BINARY_DIR (the build tree) must be set}
iface=${ANTISWAY_VCAN_IFACE:-vcan0}
# shellcheck source=tests/vcan/peer/peer-env.sh
. "$here/peer/peer-env.sh"

crane_sim=$binary_dir/tools/crane_sim/crane-sim
[ -x "$crane_sim" ] || {
  echo "FAIL: $crane_sim not built" >&2
  exit 1
}
work=$(mktemp -d "$binary_dir/peer-master.XXXXXX")
trap 'rm -rf "$work"' EXIT
started=$(date +%s%N)
status=0
node "$here/peer/master.js" --interface "$iface" --crane-sim "$crane_sim" \
  --scenario "$source_dir/config/sim/paper.yaml" --log "$work/crane-sim.log" || status=$?
echo "peer master run: $((($(date +%s%N) - started) / 1000000)) ms"
if [ "$status" != 0 ]; then
  echo "--- crane-sim log:" >&2
  cat "$work/crane-sim.log" >&2
fi
exit "$status"
