# crane-sim for tests/vcan/test_vcan_faults.cpp: the paper's crane with a hoist (crane-sim's node 4
# with its defaults: 1.5 m of rope, end stops 0.5 and 5 m), the buttons pressed and released by the
# test with cansend, no disturbance force; the hoist drive's transmitter dies at 4 s (no TPDO,
# heartbeat or EMCY from node 4 any more; it still receives, so the daemon's disable voltage closes
# its brake).
# Times are simulated seconds (in lockstep: the daemon's SYNCs, one per loop tick).
scenario:
  buttons: []
  disturbances: []
hoist: {}
faults:
  - {at_s: 4.0, node: hoist, kind: silent}
