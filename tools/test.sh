#!/usr/bin/env bash
# Builds antisway and runs every test: unit, integration, scenario, then the vcan system tests
# (directly where the kernel has vcan, otherwise inside a small VM). Installs what it needs.
# Ends with a summary (tools/test_summary.py, from each stage's ctest output, kept in
# build/release/test-logs/): per stage the tests passed, failed and skipped, by name the tests that
# needed their rerun, and the control cycle the vcan tests ran at; also when a stage failed. The
# exit status is the first failed stage's.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake --preset release
cmake --build --preset release

readonly log_dir=build/release/test-logs
# Written by tools/vcan/run-calibrated.sh; one left from an earlier run must not be reported.
readonly cycle_env=build/release/vcan-cycle.env
rm -rf "$log_dir" "$cycle_env"
mkdir -p "$log_dir"

# run_stage NAME COMMAND...: runs COMMAND, its output (stdout and stderr) both shown and kept in
# $log_dir/NAME.log, and sets stage_status to COMMAND's exit status (with pipefail: tee's only if
# tee failed and COMMAND did not).
run_stage() {
  local name=$1
  shift
  stage_status=0
  "$@" 2>&1 | tee "$log_dir/$name.log" || stage_status=$?
}

# antiswayd-sim runs in real time beside the other tests: one that fails is run once more
# (ctest prints both runs).
run_stage host ctest --preset release --label-exclude vcan -j2 --output-on-failure \
  --repeat until-pass:2
host_status=$stage_status
vcan_status=0
summary_args=(--cycle-env "$cycle_env" --stage "host tests" "$log_dir/host.log" "$host_status")
if [ ! -f tests/vcan/CMakeLists.txt ]; then
  summary_args+=(--not-run "vcan tests" "no tests/vcan/CMakeLists.txt")
elif [ "$host_status" -ne 0 ]; then
  summary_args+=(--not-run "vcan tests" "the host tests failed")
else
  # Timing inside the VM is poor (wake-ups up to 180 ms late): a vcan test that fails is rerun
  # once more before it counts as failed; ctest prints every failure it sees. The tests run at
  # the cycle the machine sustains (tools/vcan/run-calibrated.sh, which writes it to $cycle_env).
  # WITH_VCAN_GPIO_SIM=1: the kernel's GPIO simulator for test_vcan_gpio_sim (built once).
  run_stage vcan env WITH_VCAN_GPIO_SIM=1 tools/with-vcan.sh tools/vcan/run-calibrated.sh \
    ctest --test-dir build/release --label-regex vcan --output-on-failure --repeat until-pass:2
  vcan_status=$stage_status
  summary_args+=(--stage "vcan tests" "$log_dir/vcan.log" "$vcan_status")
fi

# The soak (tools/soak.sh): antiswayd-sim for 2 minutes of random presses, pushes and faults
# with the operator's fault resets, its invariants judged. It runs here, alone: after the VM has
# stopped and before .ci/run's sanitizer builds, since beside a compile or the VM its real-time
# loop would measure their load. Cost: 122 s wall, 10 s of CPU. ANTISWAY_SOAK_MINUTES (default 2;
# 0 skips it), ANTISWAY_SOAK_SEED (default 12: its 2 minutes draw a drive EMCY, a silent drive, a
# silent and an out-of-range inclinometer and an I/O-module outage). A burst of overruns that
# would trip antiswayd's overrun fault is reported as the machine's (--overrun-bursts report):
# CI's shared machine is no real-time target (a fresh-clone run on an idle machine of its kind
# saw 42 within 1 s, each a period late, with nothing else running).
soak_minutes=${ANTISWAY_SOAK_MINUTES:-2}
soak_status=0
soak_line="not run (ANTISWAY_SOAK_MINUTES=0)"
if [ "$soak_minutes" != 0 ]; then
  run_stage soak tools/soak.sh --minutes "$soak_minutes" --seed "${ANTISWAY_SOAK_SEED:-12}" \
    --out build/release/soak --build build/release --overrun-bursts report
  soak_status=$stage_status
  soak_line=$(tail -n 1 "$log_dir/soak.log")
fi

# The summary is the last word, also after "100% tests passed" and after a failed stage.
summary_status=0
/usr/bin/python3 tools/test_summary.py "${summary_args[@]}" || summary_status=$?
echo "test.sh: soak ($soak_minutes min, build/release/soak/report.txt): $soak_line"
for status in "$host_status" "$vcan_status" "$soak_status" "$summary_status"; do
  [ "$status" -eq 0 ] || exit "$status"
done
