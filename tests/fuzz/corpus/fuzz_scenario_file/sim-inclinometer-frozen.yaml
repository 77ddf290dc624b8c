# crane-sim for tests/vcan/test_vcan_faults.cpp: the paper's crane (config/sim/paper.yaml's plant,
# sensors and devices: the defaults), no disturbance force; the inclinometer's slope freezes at
# 4 s (the PDO keeps coming with the last value), 0.3 s before the forward button is released.
# A frozen reading shows only while the cart's velocity changes, and the outcome depends on how
# long the controller ran on it before the release: the button timeline (not cansend, whose
# arrival in crane time varies by a few hundred milliseconds in the VM) makes it repeatable.
# Times are simulated seconds (in lockstep: the daemon's SYNCs, one per loop tick).
scenario:
  buttons:
    - {direction: forward, press_s: 1.5, release_s: 4.3}
  disturbances: []
faults:
  - {at_s: 4.0, node: inclinometer, kind: frozen}
