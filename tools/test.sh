#!/usr/bin/env bash
# Builds antisway and runs every test: unit, integration, scenario, then the vcan system tests
# (directly where the kernel has vcan, otherwise inside a small VM). Installs what it needs.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake --preset release
cmake --build --preset release
# antiswayd --simulate runs in real time beside the other tests: one that fails is run once more
# (ctest prints both runs).
ctest --preset release --label-exclude vcan -j2 --output-on-failure --repeat until-pass:2
if [ -f tests/vcan/CMakeLists.txt ]; then
  # Timing inside the VM is poor (wake-ups up to 180 ms late): a vcan test that fails is rerun
  # once more before it counts as failed; ctest prints every failure it sees.
  tools/with-vcan.sh ctest --test-dir build/release --label-regex vcan --output-on-failure \
    --repeat until-pass:2
fi
