# The paper's crane (config/sim/paper.yaml's plant) with a hoist: crane-sim adds node 4, a CiA 402
# hoist drive in cyclic synchronous velocity mode (tools/crane_sim/hoist_402.hpp), on the plant
# with a variable rope length. Every key of the hoist section is shown with its default but
# max_rope_length_m (3 m here). The scenario timeline is paper_sim_scenario()'s (forward button
# 1-6 s, +500 N from 9 s).
plant:
  cart_mass_kg: 49.4
  payload_mass_kg: 10.0
  cart_viscous_friction_ns_per_m: 10.0
  rope_damping_nms_per_rad: 0.1
  coulomb_static_n: 150.0
  coulomb_sliding_n: 150.0
hoist:
  node_id: 4
  initial_rope_length_m: 1.5
  min_rope_length_m: 0.5
  max_rope_length_m: 3.0
  encoder_increments_per_rev: 4096
  gear_motor_revs: 20
  gear_drum_revs: 1
  drum_diameter_m: 0.2
  reeving: 1
  rope_length_at_reference_m: 1.5
  reference_position_increments: 0
  rated_torque_mnm: 2000
  speed_bandwidth_rad_s: 20.0
  integral_corner_rad_s: 2.0
  tuned_mass_kg: 10.0
  max_speed_mps: 0.5
  max_accel_mps2: 0.5
  max_force_n: 400.0
  loop_period_s: 0.001
  velocity_window_mps: 0.01
  drum_mass_kg: 0.0
  hoist_friction_ns_per_m: 0.0
