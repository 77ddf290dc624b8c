# crane-sim for tests/vcan/test_vcan_faults.cpp: the paper's crane with a hoist (crane-sim's node 4
# with its defaults: 1.5 m of rope, end stops 0.5 and 5 m), the buttons pressed and released by the
# test with cansend, no disturbance force; from 4 s the hoist's position actual value reports 9 m
# of rope while the hook hangs at 1.5 m (a slipped encoder): beyond the daemon's soft limits and a
# jump no hoist speed allows.
# Times are simulated seconds (in lockstep: the daemon's SYNCs, one per loop tick).
scenario:
  buttons: []
  disturbances: []
hoist: {}
faults:
  - {at_s: 4.0, node: hoist, kind: out_of_range, rope_length_m: 9.0}
