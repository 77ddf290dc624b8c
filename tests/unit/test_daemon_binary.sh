#!/usr/bin/env bash
# The production daemon links no simulator and knows no path of the source tree (issue 11):
# its symbols name nothing of crane-sim or the scenario runner, its strings not the checkout.
# usage: test_daemon_binary.sh ANTISWAYD SOURCE_DIR BUILD_TYPE
# The path check is for the Release build only (what is installed): the sanitizer builds keep
# assert(), whose messages carry __FILE__.
set -euo pipefail
binary=$1
source_dir=$2
build_type=${3:-Release}
fail=0
simulator=$(nm -C "$binary" | grep -E 'antisway::(crane_sim|scenario|sim)::' || true)
if [ -n "$simulator" ]; then
  echo "FAIL: $binary links simulator code:"
  printf '%s\n' "$simulator" | head -5
  fail=1
fi
if [ "$build_type" = Release ]; then
  paths=$(strings "$binary" | grep -F "$source_dir" || true)
  if [ -n "$paths" ]; then
    echo "FAIL: $binary refers to the source tree $source_dir:"
    printf '%s\n' "$paths" | head -3
    fail=1
  fi
fi
[ "$fail" -eq 0 ] && echo "ok: no simulator symbols, no source-tree path in $binary"
exit "$fail"
