# crane-sim scenario: the paper's section V plant (it differs from the controller's model in
# config/paper.yaml). Units SI unless the key says otherwise; layout in tools/crane_sim/sim_scenario.hpp.

plant:
  cart_mass_kg: 49.4                    # m_C_R (the controller assumes 38)
  payload_mass_kg: 10.0
  rope_length_m: 1.5
  cart_viscous_friction_ns_per_m: 10.0  # C_C_R (the controller assumes 20)
  rope_damping_nms_per_rad: 0.1
  gravity_mps2: 9.81
  coulomb_static_n: 150.0               # C_0, break-away
  coulomb_sliding_n: 150.0              # C_0, sliding

sensors:
  seed: 1
  cart_position: {noise_std: 0.0, delay_samples: 0}       # quantised to encoder increments
  cart_velocity: {noise_std: 1.0e-3, delay_samples: 0}
  theta: {noise_std: 3.49e-4, delay_samples: 10}          # 0.02 deg, 10 ms; quantised to 0x6000

timing:
  period_s: 0.001                       # one PID period per SYNC

nodes: {drive: 1, inclinometer: 2, io: 3}

communication:
  heartbeat_producer_ms: 100            # 0x1017 until the master writes it
  master_node: 0                        # 0x1016: the master configures it at commissioning
  master_heartbeat_timeout_ms: 0
  tpdo_transmission_type: 1             # synchronous, every SYNC

drive:                                  # CiA 402 scaling (objects 0x608F, 0x6091, 0x6092, 0x6076)
  encoder_increments_per_rev: 4096
  gear_motor_revs: 10
  gear_shaft_revs: 1
  wheel_radius_m: 0.05                  # 130380 increments per metre
  rated_torque_mnm: 5000                # 1 per mille of torque = 1 N on the cart
  max_torque_permille: 1000             # 1000 N
  velocity_kp_n_per_mps: 3000.0         # CSV velocity loop in the drive
  velocity_ti_s: 0.05
  initial_mode: 10                      # CST until the master writes 0x6060

inclinometer:
  resolution_mdeg: 10                   # 0.01 deg per count of 0x6010

io:
  forward_bit: 0
  backward_bit: 1
  external_buttons_cob_id: 0x203        # cansend vcan0 203#01 (forward), 203#02, 203#00

scenario:
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 6.0}
  disturbances:
    - {start_s: 9.0, force_n: 500.0}    # constant force on the cart from 9 s

faults: []
# e.g.
#  - {at_s: 12.0, node: inclinometer, kind: frozen, until_s: 13.0}
#  - {at_s: 14.0, node: drive, kind: emcy, code: 0x2310, error_register: 0x02}
#  - {at_s: 14.5, node: io, kind: silent}
