# crane-sim for tests/vcan/test_vcan_faults.cpp: the paper's crane (config/sim/paper.yaml's plant,
# sensors and devices: the defaults), the buttons pressed and released by the test with
# cansend vcan0 203#01 / 203#00 instead of a timeline, no disturbance force;
# the drive reports EMCY 0x2310 (continuous over current) at 4 s and enters CiA 402 Fault (fault
# reaction: disable, the cart coasts).
# Times are simulated seconds (in lockstep: the daemon's SYNCs, one per loop tick).
scenario:
  buttons: []
  disturbances: []
faults:
  - {at_s: 4.0, node: drive, kind: emcy, code: 0x2310, error_register: 0x02}
