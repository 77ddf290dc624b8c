#!/usr/bin/env bash
# antiswayctl's command line (CLI11) without a daemon: the exit status says which kind of failure
# it was (0 help, 1 the daemon could not be reached, 2 usage), the global options work before and
# after the command, and each usage error names what was wrong.
set -uo pipefail
ctl=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
# expect STATUS PATTERN ARGS...: the exit status and a line of stderr (or stdout for help).
expect() {
  local want=$1 pattern=$2
  shift 2
  "$ctl" "$@" >"$work/out" 2>"$work/err"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL: antiswayctl $* exited $got, not $want"; cat "$work/err"; failures=$((failures + 1))
  elif ! grep -qE -- "$pattern" "$work/out" "$work/err"; then
    echo "FAIL: antiswayctl $*: no '$pattern' in"; cat "$work/out" "$work/err"; failures=$((failures + 1))
  fi
}
gone="$work/no-daemon.sock"
expect 0 'Subcommands:' --help
expect 0 'fault-reset' --help
expect 0 '^antiswayctl [0-9]+\.[0-9]+' --version
# --socket before and after the command: both reach for the socket (1: not running), not usage (2).
expect 1 "antiswayd is not running or the socket path is wrong: $gone" --socket "$gone" status
expect 1 "antiswayd is not running or the socket path is wrong: $gone" status --socket "$gone"
expect 1 "$gone" status --json --timeout 0.5 --socket "$gone"
expect 1 "$gone" fault-reset --socket "$gone"
expect 1 "$gone" trace --seconds 2 --socket "$gone"
ANTISWAYD_SOCKET="$gone" expect 1 "$gone" status
# Usage errors name the problem.
expect 2 "unknown command 'stauts'" --socket "$gone" stauts
expect 2 'subcommand is required' --socket "$gone"
expect 2 'seconds is required' trace --socket "$gone"
expect 2 'timeout needs a positive number of seconds' --timeout -1 status
expect 2 'seconds needs a positive number of seconds' trace --seconds 0 --socket "$gone"
expect 2 'not expected: extra' fault-reset extra --socket "$gone"
# The jog: the operator's confirmation is needed (stdin here is not a terminal), a negative speed is
# a backward jog (a value, not an option), and its options are checked before the socket is used.
expect 2 "jog needs the operator's confirmation: run it at a terminal, or pass --yes" \
  jog --axis trolley --speed 0.05 --distance 0.05 --socket "$gone" </dev/null
expect 1 "$gone" jog --axis trolley --speed -0.05 --distance 0.05 --yes --socket "$gone"
expect 2 'axis' jog --axis bridge --speed 0.05 --distance 0.05 --yes --socket "$gone"
expect 2 'distance is required' jog --axis trolley --speed 0.05 --yes --socket "$gone"
expect 2 'speed needs a non-zero speed' jog --axis trolley --speed 0 --distance 0.05 --yes
expect 2 'distance needs a positive distance' jog --axis trolley --speed 0.05 --distance -1 --yes
expect 2 'observed' jog --axis trolley --speed 0.05 --distance 0.05 --yes --observed maybe
[ "$failures" -eq 0 ] && echo "test_antiswayctl_cli: every case as expected"
exit "$failures"
