#!/usr/bin/env bash
# Runs COMMAND (the vcan tests) at the control cycle this machine sustains for the whole daemon.
# Meant to run with vcan0 up, i.e. under tools/with-vcan.sh:
#   tools/with-vcan.sh tools/vcan/run-calibrated.sh ctest --test-dir build/release -L vcan
# First vcan-calibrate (tests/vcan/vcan_calibrate.cpp) runs antiswayd against crane-sim at 1, 2,
# 5 and 10 ms and picks the fastest that held; its KEY=VALUE lines (ANTISWAY_VCAN_CYCLE_S, the
# measured wake-up latencies) are exported for COMMAND and kept in BUILD_DIR/vcan-cycle.env for
# tools/test.sh's summary. ANTISWAY_VCAN_CYCLE_S set beforehand skips the calibration.
#
# Environment: ANTISWAY_BINARY_DIR (default build/release), ANTISWAY_VCAN_CALIBRATE_S (loop time
# per candidate cycle, default 3).
set -euo pipefail
cd "$(dirname "$0")/../.."
build_dir=${ANTISWAY_BINARY_DIR:-build/release}
env_file=$build_dir/vcan-cycle.env
if [ -n "${ANTISWAY_VCAN_CYCLE_S:-}" ]; then
  echo "run-calibrated: ANTISWAY_VCAN_CYCLE_S=$ANTISWAY_VCAN_CYCLE_S given: no calibration"
  printf 'ANTISWAY_VCAN_CYCLE_S=%s\nANTISWAY_VCAN_CYCLE_HELD=given\n' "$ANTISWAY_VCAN_CYCLE_S" \
    >"$env_file"
else
  calibrate=$build_dir/tests/vcan/vcan-calibrate
  [ -x "$calibrate" ] || {
    echo "run-calibrated: $calibrate is missing (build the release preset first)" >&2
    exit 125
  }
  ANTISWAY_SOURCE_DIR=$(pwd) ANTISWAY_BINARY_DIR=$(cd "$build_dir" && pwd) \
    "$calibrate" --out "$env_file" --seconds "${ANTISWAY_VCAN_CALIBRATE_S:-3}"
fi
set -a
# shellcheck disable=SC1090
. "$env_file"
set +a
exec "$@"
