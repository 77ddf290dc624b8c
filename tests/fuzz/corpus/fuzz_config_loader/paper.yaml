# The parameters of the paper's section V (MPC-PID control of operator-in-the-loop overhead cranes).
# Units are SI; every key is documented in README.md. Absent keys take these same values.

model:                                  # the controller's linear model, Table I
  cart_mass_kg: 38.0                    # m_C
  payload_mass_kg: 10.0                 # m_p
  rope_length_m: 1.5                    # l
  cart_viscous_friction_ns_per_m: 20.0  # C_C
  rope_damping_nms_per_rad: 0.1         # C_p
  gravity_mps2: 9.81

limits:                                 # (10) and (11)
  force_max_n: 1000.0
  force_min_n: -1000.0
  cart_velocity_max_mps: 1.2
  cart_velocity_min_mps: -1.2

mpc:                                    # the OCP (7)-(9)
  period_s: 0.024                       # T_S_MPC
  prediction_horizon: 30                # N_P
  control_horizon: 5                    # N_C
  weight_sway_rate: 5.0e-4              # lambda_1
  weight_force: 3.0e-6                  # lambda_u
  solver: active-set                    # active-set (bounded, fast) | ipopt (reference)
  max_iterations: 100

reference:
  speed_mps: 1.0                        # alpha of equation (6)

pid:                                    # the inner cart velocity loop (ISA form)
  period_s: 0.001                       # T_S_PID
  kp: 1800.0                            # N per m/s
  ti_s: 0.2778
  td_s: 0.0056
  derivative_filter_n: 20.0
  derivative_on: error                  # error (the paper) | measurement

controller:
  scheme: mpc-pid                       # mpc-pid | mpc | zv-pid | pid
  velocity_reference: per-period        # per-period (the paper) | per-substep

estimator:                              # Kalman filter (crane-scenario --estimator), matched to sensors:
  cart_position_noise_m: 3.0e-6         #   sqrt(noise^2 + resolution^2 / 12) of each channel
  cart_velocity_noise_mps: 1.0e-3
  theta_noise_rad: 3.6e-4
  theta_delay_steps: 10                 #   the inclinometer's delay in PID periods
  force_noise_n: 50.0                   # unmodelled force (friction, disturbance), N
  force_drift_n_per_sqrt_s: 3000.0      # random walk of the estimated unmodelled force
  theta_accel_noise_rad_s2: 0.05        # process noise on the sway acceleration

plant:                                  # the simulated crane: Table I except these mismatches
  cart_mass_kg: 49.4                    # m_C_R
  payload_mass_kg: 10.0
  rope_length_m: 1.5
  cart_viscous_friction_ns_per_m: 10.0  # C_C_R
  rope_damping_nms_per_rad: 0.1
  coulomb_static_n: 150.0               # C_0, break-away
  coulomb_sliding_n: 150.0              # C_0, sliding

sensors:                                # the simulated sensors (noise std, resolution, delay)
  cart_position: {noise_std: 0.0, resolution: 1.0e-5, delay_samples: 0}        # encoder, m
  cart_velocity: {noise_std: 1.0e-3, resolution: 0.0, delay_samples: 0}        # drive, m/s
  theta: {noise_std: 3.49e-4, resolution: 1.745e-4, delay_samples: 10}         # inclinometer, rad

scenario:
  seed: 1                               # of the sensor noise
  duration_s: 15.0
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 6.0}
  disturbances:
    - {start_s: 9.0, force_n: 500.0}    # constant force on the cart from 9 s
