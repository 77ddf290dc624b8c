#!/usr/bin/env bash
# usage: test_layers.sh BUILD_DIR PROBE=allowed|forbidden ...
# Builds each probe target (tests/layers/CMakeLists.txt): an allowed include must compile, a
# forbidden one must fail because the header is not on the layer's include path.
set -uo pipefail
build=$1
shift
fail=0
for probe in "$@"; do
  name=${probe%%=*}
  want=${probe##*=}
  log=$(cmake --build "$build" --target "$name" 2>&1)
  rc=$?
  if [ "$want" = allowed ]; then
    if [ "$rc" -ne 0 ]; then
      echo "FAIL: $name should compile (the rule allows it):"
      printf '%s\n' "$log" | grep -m3 -E 'error|fatal'
      fail=1
    else
      echo "ok: $name compiles"
    fi
  else
    if [ "$rc" -eq 0 ]; then
      echo "FAIL: $name compiled: a lower layer can include a higher one"
      fail=1
    elif ! printf '%s\n' "$log" | grep -qi 'no such file or directory\|file not found'; then
      echo "FAIL: $name failed, but not for a missing include:"
      printf '%s\n' "$log" | grep -m3 -E 'error|fatal'
      fail=1
    else
      echo "ok: $name refused (not on the layer's include path)"
    fi
  fi
done
exit "$fail"
