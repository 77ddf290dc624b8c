# crane-sim for tests/vcan/test_vcan_faults.cpp: the paper's crane (config/sim/paper.yaml's plant,
# sensors and devices: the defaults), the buttons pressed and released by the test with
# cansend vcan0 203#01 / 203#00 instead of a timeline, no disturbance force;
# the inclinometer's slope freezes at 4 s (the PDO keeps coming with the last value).
# Times are simulated seconds (in lockstep: the daemon's SYNCs, one per loop tick).
scenario:
  buttons: []
  disturbances: []
faults:
  - {at_s: 4.0, node: inclinometer, kind: frozen}
