#!/usr/bin/env bash
# tools/plot_scenario.py on two hand-written runs of 7 s at 100 Hz: the button pressed at 1 s and
# released at 3 s, a 200 N push on the cart from 5 s to 5.5 s. Checks that every figure is written
# as a PNG, that the events the script marks are exactly press 1 s, release 3 s and push 5 s (the
# pulse's end is no push), and that the overview's legend names the runs by metrics.json's scheme
# and estimator (not the folder's name) and labels the daemon's run (the one with loop_stats.json)
# as antiswayd's.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# trace.csv: t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance
write_trace() {  # DIR GAIN: a run whose response is GAIN times the reference
  awk -v gain="$2" 'BEGIN {
    print "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance"
    for (i = 0; i < 700; i++) {
      t = i / 100.0
      w = (i >= 100 && i < 300) ? 1.0 : 0.0
      d = (i >= 500 && i < 550) ? 200.0 : 0.0
      v = gain * w
      printf "%.2f,%.1f,%.3f,%.3f,%.3f,%.4f,0,%.1f,0,%.1f\n", \
        t, w, v, v * t, v, -0.05 * v, 100 * v - d, d
    }
  }' >"$1/trace.csv"
}
mkdir -p "$work/daemon-run" "$work/folder-b"
write_trace "$work/daemon-run" 1.0
write_trace "$work/folder-b" 0.9
printf '{"max_abs_theta_deg": 3.0, "peak_force_n": 300}\n' >"$work/daemon-run/metrics.json"
printf '{"ticks": 700, "overruns": 0}\n' >"$work/daemon-run/loop_stats.json"
printf '{"scheme": "mpc-pid", "estimator": "kalman", "max_abs_theta_deg": 2.5}\n' \
  >"$work/folder-b/metrics.json"

failures=0
fail() {
  echo "FAIL: $1"
  failures=$((failures + 1))
}
# The daemon's run gets its scheme as --label, as tools/main.sh passes it.
status=0
/usr/bin/python3 "$root/tools/plot_scenario.py" --out "$work/plots" --print-events --print-labels \
  --label antisway "$work/daemon-run" "$work/folder-b" >"$work/stdout" 2>"$work/stderr" || status=$?
if [ "$status" -ne 0 ]; then
  cat "$work/stderr"
  fail "plot_scenario.py exited with $status"
fi

for png in fig4_reference fig5_disturbance fig6_payload_velocity fig7_theta fig8_cart_velocity \
  fig9_force overview; do
  f="$work/plots/$png.png"
  if [ ! -s "$f" ] || [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" != 89504e470d0a1a0a ]; then
    fail "$png.png not written as a PNG"
  fi
  grep -qxF "$f" "$work/stdout" || fail "$png.png not in the list of written files"
done

events=$(grep -E '^(press|release|push) ' "$work/stdout" || true)
expected=$'press 1.000\nrelease 3.000\npush 5.000'
[ "$events" = "$expected" ] || fail "events: got [$events], expected [$expected]"

labels=$(grep '^label ' "$work/stdout" || true)
for want in 'label antiswayd (antisway)' 'label mpc-pid (estimator: kalman)' \
  'label reference w (the same for all 2 runs)' 'label disturbance (the same for all 2 runs)'; do
  grep -qxF -- "$want" <<<"$labels" || fail "no legend entry: ${want#label }"
done
grep -q 'folder-b' <<<"$labels" && fail "a legend entry shows the folder's name: $labels"
[ "$(wc -l <<<"$labels")" -eq 4 ] || fail "expected 4 legend entries, got: $labels"

# A force there from the first sample (config/suite/constant-push.yaml) is a push at the first
# sample; a ramp of the reference is one press; a reversal without a release is a press.
first=$(/usr/bin/python3 -c '
import sys; sys.path.insert(0, sys.argv[1])
import numpy as np, scenario_io
t = np.arange(0.0, 4.0, 0.01)
w = np.clip((t - 1.0) * 10.0, 0.0, 1.0) - 2.0 * (t >= 2.5)
ev = scenario_io.trace_events({"t": t, "w": w, "disturbance": np.full_like(t, 200.0)})
print(" ".join(f"{k}@{v:.2f}" for k, v in ev))' "$root/tools")
[ "$first" = "push@0.00 press@1.01 press@2.50" ] ||
  fail "first-sample push, ramp, reversal: got [$first]"

# Without hoist.csv there is no rope figure; with one (crane-scenario with a hoist), the rope's
# figure is written, and a hoist.csv with another header is refused naming the file.
[ -e "$work/plots/fig10_rope_length.png" ] && fail "a rope figure without hoist.csv"
awk 'BEGIN { print "t,rope_length_m,rope_speed_mps,hoist_reference_mps"
  for (i = 0; i < 700; i++) printf "%.2f,%.3f,-0.1,-0.1\n", i / 100.0, 4.0 - 0.001 * i }' \
  >"$work/folder-b/hoist.csv"
status=0
/usr/bin/python3 "$root/tools/plot_scenario.py" --out "$work/plots-hoist" "$work/daemon-run" \
  "$work/folder-b" >"$work/stdout-hoist" 2>"$work/stderr-hoist" || status=$?
[ "$status" -eq 0 ] || fail "with hoist.csv: exit $status: $(cat "$work/stderr-hoist")"
f="$work/plots-hoist/fig10_rope_length.png"
if [ ! -s "$f" ] || [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" != 89504e470d0a1a0a ]; then
  fail "fig10_rope_length.png not written as a PNG"
fi
sed -i '1s/.*/t,rope/' "$work/folder-b/hoist.csv"
status=0
/usr/bin/python3 "$root/tools/plot_scenario.py" --out "$work/plots-hoist2" "$work/folder-b" \
  >/dev/null 2>"$work/stderr-hoist2" || status=$?
[ "$status" -eq 2 ] || fail "a bad hoist.csv: exit $status, expected 2"
grep -q 'folder-b/hoist.csv: header' "$work/stderr-hoist2" || fail "the refusal does not name hoist.csv"
rm "$work/folder-b/hoist.csv"

# A run directory without metrics.json is refused (exit 2), naming the file.
mkdir -p "$work/no-metrics"
write_trace "$work/no-metrics" 1.0
status=0
/usr/bin/python3 "$root/tools/plot_scenario.py" --out "$work/plots2" "$work/no-metrics" \
  >/dev/null 2>"$work/stderr2" || status=$?
[ "$status" -eq 2 ] || fail "a run without metrics.json: exit $status, expected 2"
grep -q 'no-metrics/metrics.json: no such file' "$work/stderr2" ||
  fail "the refusal does not name metrics.json"

[ "$failures" -eq 0 ] &&
  echo "test_plot_scenario_script: figures, events and legend as hand-written"
exit "$failures"
