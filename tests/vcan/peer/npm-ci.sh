#!/usr/bin/env bash
# Installs the vcan tests' CANopen peer (node-canopen and the socketcan addon, exact versions from
# package-lock.json) into DEST/node_modules with `npm ci` from the npm registry; nothing is
# committed but package.json and package-lock.json. Idempotent: a DEST whose stamp matches the
# lock file is left alone (prints "up to date").
#
#   tests/vcan/peer/npm-ci.sh [--keep-going] DEST    (the build runs it: BUILD/tests/vcan/peer)
#
# --keep-going: a failure is a warning and the exit status 0 (the build must not depend on the
# registry being reachable; the peer tests then fail, naming this script).
#
# The two native addons (socketcan, node-crc) are built by node-gyp against the headers of the
# Node.js that runs them, found next to the node binary (PREFIX/include/node, which Debian's and
# NodeSource's nodejs packages ship): --nodedir keeps node-gyp from downloading headers from
# nodejs.org, which the build machines cannot reach. Inside the tools/with-vcan.sh VM there is no
# network at all: the build (on the host) runs this first, the tests only check its stamp.
# Exit status: 0 installed or up to date, 1 npm ci failed (its log is DEST/npm-ci.log), 2 usage,
# 3 no node/npm or no Node headers.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
keep_going=0
if [ "${1:-}" = --keep-going ]; then
  keep_going=1
  shift
fi
[ $# -eq 1 ] || {
  echo "usage: $0 [--keep-going] DEST" >&2
  exit 2
}
dest=$1
fail() {
  local status=$1
  shift
  echo "npm-ci: $*" >&2
  if [ "$keep_going" = 1 ]; then
    echo "npm-ci: warning: the CANopen peer is not installed; the test_peer_* vcan tests will fail" >&2
    exit 0
  fi
  exit "$status"
}
for tool in node npm; do
  command -v "$tool" >/dev/null || fail 3 "$tool not found (Debian: apt-get install nodejs npm)"
done
node_prefix=$(dirname "$(dirname "$(readlink -f "$(command -v node)")")")
[ -f "$node_prefix/include/node/node.h" ] ||
  fail 3 "no Node.js headers at $node_prefix/include/node (needed to build the socketcan addon" \
    "offline); install the nodejs package that ships them"
mkdir -p "$dest"
stamp=$dest/node_modules/.antisway-lock.sha256
want="$(cat "$here/package.json" "$here/package-lock.json" | sha256sum | cut -d' ' -f1) node $(stat -L -c "%s %Y" "$(command -v node)")"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  echo "npm-ci: $dest/node_modules up to date"
  exit 0
fi
cp "$here/package.json" "$here/package-lock.json" "$dest/"
started=$(date +%s%N)
if ! (cd "$dest" && npm ci --no-audit --no-fund --nodedir="$node_prefix" >npm-ci.log 2>&1); then
  tail -n 20 "$dest/npm-ci.log" >&2
  fail 1 "npm ci in $dest failed (above: the last lines of $dest/npm-ci.log)"
fi
# The addons are what can go wrong silently (an install script skipped): load them now.
if ! (cd "$dest" && node -e "require('socketcan'); require('canopen')" >>npm-ci.log 2>&1); then
  tail -n 20 "$dest/npm-ci.log" >&2
  fail 1 "the installed socketcan/canopen do not load (above: the end of $dest/npm-ci.log)"
fi
echo "$want" >"$stamp"
echo "npm-ci: installed $dest/node_modules in $((($(date +%s%N) - started) / 1000000)) ms"
