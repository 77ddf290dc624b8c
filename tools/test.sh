#!/usr/bin/env bash
# Builds antisway and runs every test: unit, integration, scenario, then the vcan system tests
# (directly where the kernel has vcan, otherwise inside a small VM). Installs what it needs.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake --preset release
cmake --build --preset release
ctest --preset release --label-exclude vcan -j2
if [ -f tests/vcan/CMakeLists.txt ]; then
  tools/with-vcan.sh ctest --test-dir build/release --label-regex vcan --output-on-failure
fi
