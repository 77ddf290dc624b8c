#!/usr/bin/env bash
# tools/test_summary.py (the summary at the end of tools/test.sh) on real ctest 3.25 output kept in
# tests/fixtures/ctest_output/ (see its README.md): the counts, by name the tests that needed a
# rerun, failed or were skipped, the vcan cycle, and that neither an incomplete log nor a stage's
# exit status is hidden. Each case's whole summary must equal expected/CASE.txt, and its last line
# the one given here. UPDATE_EXPECTED=1 rewrites expected/*.txt (review the diff).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
fixtures=$root/tests/fixtures/ctest_output
cd "$fixtures"
summary=(/usr/bin/python3 "$root/tools/test_summary.py")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0

fail() {
  echo "FAIL $*"
  failures=$((failures + 1))
}

# check CASE LAST_LINE ARGS...: the summary of ARGS is expected/CASE.txt and ends with LAST_LINE.
check() {
  local name=$1 last=$2
  shift 2
  local out=$work/$name.txt status=0
  "${summary[@]}" "$@" >"$out" || status=$?
  if [ "$status" -ne 0 ]; then
    fail "$name: exit status $status"
    return
  fi
  if [ "${UPDATE_EXPECTED:-0}" = 1 ]; then
    cp "$out" "expected/$name.txt"
  fi
  local got_last
  got_last=$(tail -n 1 "$out")
  if [ "$got_last" != "$last" ]; then
    fail "$name: last line"
    echo "  expected: $last"
    echo "  got:      $got_last"
  elif ! diff -u "expected/$name.txt" "$out"; then
    fail "$name: summary differs from expected/$name.txt"
  else
    echo "ok   $name"
  fi
}

check all_passed \
  "test.sh: 8 passed, 0 failed, 0 skipped; vcan tests not run (no tests/vcan/CMakeLists.txt); vcan cycle not measured" \
  --cycle-env no_such.env --stage "host tests" host_passed.log 0 \
  --not-run "vcan tests" "no tests/vcan/CMakeLists.txt"

# ctest said "100% tests passed" in both stages; two tests passed only on their rerun.
check reruns_passed \
  "test.sh: 12 passed (2 needed a rerun: test_daemon_simulate, test_vcan_faults), 0 failed, 1 skipped (test_candump_cansend); vcan cycle 5 ms" \
  --cycle-env cycle_held.env --stage "host tests" host_rerun.log 0 \
  --stage "vcan tests" vcan_vm_rerun.log 0

check vcan_failed \
  "test.sh: FAILED: 11 passed (2 needed a rerun: test_vcan_faults, test_vcan_master_crane_sim), 1 failed (test_vcan_daemon), 1 skipped (test_candump_cansend); vcan cycle 10 ms (no cycle held)" \
  --cycle-env cycle_none_held.env --stage "host tests" host_passed.log 0 \
  --stage "vcan tests" vcan_vm_failed.log 8

# The VM died during test_vcan_faults (with-vcan: exit status 125): 3 of 5 tests have a result.
check vcan_truncated \
  "test.sh: FAILED: 9 passed, 1 failed (test_vcan_daemon), 1 skipped (test_candump_cansend); vcan tests: results of only 3 of 5 tests in the log (test_vcan_faults started, no result); vcan cycle not measured" \
  --cycle-env no_such.env --stage "host tests" host_passed.log 0 \
  --stage "vcan tests" vcan_vm_truncated.log 125

# Every kind of result line, and a test whose output (shown on failure) looks like result lines.
check result_kinds \
  "test.sh: FAILED: 3 passed (2 needed a rerun: test_flaky, test_flaky_timeout), 7 failed (test_fail, test_timeout, test_notrun, test_regex_fail, test_segv, test_tricky_output, test_pass_warn_is_fine), 2 skipped (test_skip, test_disabled); vcan tests not run (the host tests failed); vcan cycle not measured" \
  --cycle-env no_such.env --stage "host tests" result_kinds.log 8 \
  --not-run "vcan tests" "the host tests failed"

check no_tests \
  "test.sh: 0 passed, 0 failed, 0 skipped; host tests: no tests found; vcan cycle not measured" \
  --stage "host tests" host_no_tests.log 0

# The stage ended before ctest started (no log at all); a cycle file without the cycle.
check no_log \
  "test.sh: FAILED: 8 passed, 0 failed, 0 skipped; vcan tests: cannot read no_such.log: No such file or directory, exit status 125; vcan cycle not measured" \
  --cycle-env cycle_bad.env --stage "host tests" host_passed.log 0 \
  --stage "vcan tests" no_such.log 125

check cycle_given \
  "test.sh: 4 passed (1 needed a rerun: test_vcan_faults), 0 failed, 1 skipped (test_candump_cansend); vcan cycle 2 ms (given)" \
  --cycle-env cycle_given.env --stage "vcan tests" vcan_vm_rerun.log 0

# Line ends of a serial console (\r\n) change nothing.
sed 's/$/\r/' vcan_vm_failed.log >"$work/crlf.log"
crlf_last=$("${summary[@]}" --stage "vcan tests" "$work/crlf.log" 8 | tail -n 1)
expected_crlf="test.sh: FAILED: 3 passed (2 needed a rerun: test_vcan_faults, test_vcan_master_crane_sim), 1 failed (test_vcan_daemon), 1 skipped (test_candump_cansend); vcan cycle not measured"
if [ "$crlf_last" = "$expected_crlf" ]; then echo "ok   crlf"; else fail "crlf: got: $crlf_last"; fi

# Wrong usage is an error (exit status 2), not an empty summary.
for args in "" "--stage host host_passed.log x" "--stage host host_passed.log"; do
  status=0
  # shellcheck disable=SC2086 # the cases are word lists
  "${summary[@]}" $args >/dev/null 2>&1 || status=$?
  if [ "$status" -eq 2 ]; then echo "ok   usage: '$args'"; else fail "usage '$args': exit status $status"; fi
done

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "all checks passed"
