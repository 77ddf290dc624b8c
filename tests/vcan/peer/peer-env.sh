# shellcheck shell=bash
# binary_dir: the build tree, set by the sourcing script.
# shellcheck disable=SC2154
# Sourced by the tests/vcan/test_peer_*.sh scripts: makes the installed peer (node-canopen,
# socketcan) visible to node as NODE_PATH. Outside the VM (a host with vcan and network) a missing
# or stale install is made here; inside the tools/with-vcan.sh VM, which has no network, it must
# come from the build (tests/vcan/peer/npm-ci.sh, run by the vcan-peer-npm target on the host), and
# its absence is a failure that says so.
peer_dest=$binary_dir/tests/vcan/peer
peer_src=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
peer_stamp=$peer_dest/node_modules/.antisway-lock.sha256
command -v node >/dev/null || {
  echo "FAIL: node (Node.js) not found" >&2
  exit 1
}
peer_want="$(cat "$peer_src/package.json" "$peer_src/package-lock.json" | sha256sum | cut -d' ' -f1) node $(stat -L -c "%s %Y" "$(command -v node)")"
if [ ! -f "$peer_stamp" ] || [ "$(cat "$peer_stamp")" != "$peer_want" ]; then
  if ! "$peer_src/npm-ci.sh" "$peer_dest"; then
    echo "FAIL: the CANopen peer is not installed in $peer_dest and npm ci failed here (inside" \
      "the tools/with-vcan.sh VM there is no network: build the tree on the host first, which runs" \
      "tests/vcan/peer/npm-ci.sh, or run it by hand: tests/vcan/peer/npm-ci.sh $peer_dest)" >&2
    exit 1
  fi
fi
export NODE_PATH=$peer_dest/node_modules
