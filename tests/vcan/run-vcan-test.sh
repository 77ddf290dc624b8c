#!/usr/bin/env bash
# Runs one vcan test command once vcan0 (or $ANTISWAY_VCAN_IFACE) is known to be up.
# Without the interface the test is skipped (77, ctest SKIP_RETURN_CODE), unless it runs under
# tools/with-vcan.sh (ANTISWAY_WITH_VCAN=1): there a missing interface is a failure.
set -euo pipefail
iface=${ANTISWAY_VCAN_IFACE:-vcan0}
flags_file=/sys/class/net/$iface/flags
if [ ! -r "$flags_file" ] || ((($(cat "$flags_file") & 0x1) == 0)); then
  if [ "${ANTISWAY_WITH_VCAN:-0}" = 1 ]; then
    echo "FAIL: $iface is not up although this runs under tools/with-vcan.sh" >&2
    exit 1
  fi
  echo "SKIP: no $iface up here; run the vcan tests as: tools/with-vcan.sh ctest -L vcan ..." >&2
  exit 77
fi
exec "$@"
