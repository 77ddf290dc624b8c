# antiswayd against crane-sim (tools/crane_sim, scenario config/sim/paper.yaml) on vcan0 or the
# in-process bus: the CAN sections matching the simulated devices. Keys as in
# config/commissioning.yaml; the controller sections default to config/paper.yaml's values.
#
# crane-sim's devices: vendor 0x00000A5A (a simulation, not a registered vendor), product codes
# 0x402 / 0x410 / 0x401, revision 0x00010000; drive 4096 increments per motor revolution, gear
# 10:1, wheel 0.05 m, rated torque 0x6076 = 5000 mNm (1 per mille = 1 N on the cart); slope
# resolution 0x6000 = 10 (0.01 deg); buttons on bits 0 and 1 of the I/O module's 0x6000:01.

can:
  interface: vcan0
  bitrate_bps: 1000000
  sync_period_s: 0.001
  master_node_id: 127
  master_heartbeat_ms: 100
  sdo_timeout_s: 0.2

drive:
  node_id: 1
  identity: {vendor_id: 0x00000A5A, product_code: 0x00000402, revision: 0x00010000}
  heartbeat_producer_ms: 100
  heartbeat_timeout_ms: 250
  master_heartbeat_timeout_ms: 250      # crane-sim faults the drive (EMCY 0x8130) after this
  mode: torque
  clear_halt_before_mode_change: true
  tpdo1_cob_id: 0x181
  tpdo2_cob_id: 0x281
  rpdo1_cob_id: 0x201
  scaling:
    counts_per_motor_revolution: 4096
    gear_ratio: 10.0
    wheel_radius_m: 0.05
    velocity_unit_counts_per_s: 1.0
    rated_torque_mnm: from_device       # crane-sim answers 5000
    gear_efficiency: 1.0
    invert_direction: false

inclinometer:
  node_id: 2
  identity: {vendor_id: 0x00000A5A, product_code: 0x00000410, revision: 0x00010000}
  heartbeat_producer_ms: 100
  heartbeat_timeout_ms: 250
  tpdo1_cob_id: 0x182
  resolution_mdeg: from_device          # crane-sim answers 10
  mounting_offset_deg: 0.0
  invert_sign: false
  stale_after_s: 0.02
  max_abs_angle_deg: 28.65

buttons:
  source: can
  can:
    node_id: 3
    identity: {vendor_id: 0x00000A5A, product_code: 0x00000401, revision: 0x00010000}
    heartbeat_producer_ms: 100
    heartbeat_timeout_ms: 250
    tpdo1_cob_id: 0x183                 # cansend vcan0 203#01 reaches it through crane-sim
    forward_bit: 0
    backward_bit: 1
    active_low: false
    debounce_samples: 3
    stale_after_s: 0.1

estimator:                              # matched to crane-sim's sensors (config/sim/paper.yaml):
  cart_position_noise_m: 3.0e-6         #   encoder increments of 1/130380 m
  cart_velocity_noise_mps: 1.0e-3
  theta_noise_rad: 3.6e-4               #   0.02 deg noise, 0.01 deg resolution
  theta_delay_steps: 10                 #   the inclinometer's 10 ms
