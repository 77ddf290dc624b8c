#!/usr/bin/env bash
# tools/suite_readme.py's goals table on a hand-made suite run of three cases: every verdict and
# figure below is computed by hand from the numbers in suite.csv (goals: residual swing <= 10 mm
# median and <= 25 mm worst, better than zv-pid on every case, settling within 1.5 pendulum
# periods, RMS speed error <= 3 % median, chatter <= 2x zv-pid, MPC p99 <= 50 us), and nothing
# outside the two marked blocks of the README may change.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/suite"
header=case,scheme,residual_swing_mm,residual_swing_deg,swing_after_stop_mm,settling_s,stop_distance_m,peak_sway_deg,rms_speed_error_pct,chatter_per_s,solve_us_median,solve_us_p99,solve_us_max,solves_not_optimal,rope_estimate_error_pct,last_release_s,residual_from_s,residual_to_s,stopped_s,rope_length_m,pendulum_period_s,speed_mps,force_limit_n
cat >"$work/suite/suite.csv" <<CSV
$header
a,antisway,8,0.5,1,2.0,0.5,3,2,10,1,10,20,0,0.1,5,6,8,7,1,2.0,1,1000
a,zv-pid,10,0.6,1,2.8,0.6,3,5,10,,,,,0.1,5,6,8,7,1,2.0,1,1000
b,antisway,12,0.7,1,3.2,0.7,3,4,20,1,60,80,0,0.1,5,6,8,7,1,2.0,1,1000
b,zv-pid,11,0.6,1,4.0,0.8,3,5,10,,,,,0.1,5,6,8,7,1,2.0,1,1000
c,antisway,30,1.7,1,,,3,,30,1,20,30,0,0.1,5,6,8,,1,2.0,1,1000
c,zv-pid,40,2.3,1,1.0,0.3,3,,20,,,,,0.1,5,6,8,7,1,2.0,1,1000
CSV
printf '# Suite\n\nintro line\n\n## Summary over the cases\n\n| metric | x |\n|---|---|\n\n## Per case\n' \
  >"$work/suite/suite.md"
printf 'before\n<!-- suite:begin -->\nold\n<!-- suite:end -->\nmiddle\n<!-- goals:begin -->\nold\n<!-- goals:end -->\nafter\n' \
  >"$work/README.md"
/usr/bin/python3 "$root/tools/suite_readme.py" --suite "$work/suite" --readme "$work/README.md" >/dev/null

failures=0
expect() {
  if ! grep -qxF -- "$1" "$work/README.md"; then
    echo "FAIL: no line: $1"
    failures=$((failures + 1))
  fi
}
# Residual: antisway 8, 12, 30 -> median 12 (1.2 x 10), worst 30 (1.2 x 25).
expect '| residual swing <= 10 mm median, <= 25 mm worst | 12.0 mm median, 30.0 mm worst (`c`) | no: median 1.2x, worst 1.2x the goal |'
# Against zv-pid 10, 11, 40: better on a and c, not on b.
expect '| better than `zv-pid` on every case (residual swing) | 2 of 3: not `b` 12.0 mm against 11.0 | no: 1 case |'
# Settling over a 2 s period: 1.0, 1.6 periods and never; zv-pid 1.4, 2.0, 0.5 -> 2 within.
expect '| settling within 1.5 pendulum periods | median 1.30 periods; within on 1 of 3, worst never (`c`); `zv-pid` within on 2 | no: 2 cases, worst never settles |'
# RMS: 2 and 4 (c has no long press) -> median 3.0, at the goal.
expect '| RMS speed error <= 3 % of alpha (median of the 2 cases with a long press) | median 3.00 %, worst 4.0 % (`b`) | yes |'
# Chatter against zv-pid: 10/10, 20/10, 30/20 -> at most 2.00 x, at the goal; median 20.
expect '| force chatter <= 2 x `zv-pid` on every case | median 20.0 /s, at most 2.00 x `zv-pid` (`b`) | yes |'
# MPC p99 10, 60, 20 -> 60 us, 1.2 x 50.
expect '| MPC step p99 <= 50 us on every case | worst p99 60.0 us (`b`; wall time on a shared machine) | no: 1.2x |'
for line in before middle after; do expect "$line"; done
if grep -qx old "$work/README.md"; then
  echo "FAIL: a marked block was not replaced"
  failures=$((failures + 1))
fi
[ "$failures" -eq 0 ] && echo "test_suite_readme_script: all lines as computed by hand"
exit "$failures"
