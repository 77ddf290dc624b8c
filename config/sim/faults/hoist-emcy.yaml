# crane-sim for tests/vcan/test_vcan_faults.cpp: the paper's crane with a hoist (crane-sim's node 4
# with its defaults: 1.5 m of rope, end stops 0.5 and 5 m), the buttons pressed and released by the
# test with cansend, no disturbance force; the hoist drive reports EMCY 0x2310 (continuous over
# current) at 4 s and enters CiA 402 Fault (fault reaction: disable, its brake closes).
# Times are simulated seconds (in lockstep: the daemon's SYNCs, one per loop tick).
scenario:
  buttons: []
  disturbances: []
hoist: {}
faults:
  - {at_s: 4.0, node: hoist, kind: emcy, code: 0x2310, error_register: 0x02}
