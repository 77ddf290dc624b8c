# The 1 t workshop crane positioned by jogging: taps of 0.2-0.6 s in both directions, as an
# operator does to place a load over a machine.
# Every key is documented in README.md; the controller runs with tuning: auto (no per-case gains).

description: >-
  1 t workshop crane jogged with taps of 0.2-0.6 s in both directions.

model:                                  # what the controller is told
  cart_mass_kg: 300.0
  payload_mass_kg: 1000.0
  rope_length_m: 3.0
  cart_viscous_friction_ns_per_m: 200.0
  rope_damping_nms_per_rad: 28.3

limits:
  force_max_n: 2000.0
  force_min_n: -2000.0
  cart_velocity_max_mps: 0.6
  cart_velocity_min_mps: -0.6

reference:
  speed_mps: 0.5                        # alpha

controller:
  tuning: auto

estimator:                              # matched to the sensors' datasheet values
  cart_position_noise_m: 2.9e-6
  cart_velocity_noise_mps: 1.0e-3
  theta_noise_rad: 3.53e-4
  theta_delay_steps: 10

plant:                                  # the simulated crane (the truth)
  cart_mass_kg: 300.0
  payload_mass_kg: 1000.0
  rope_length_m: 3.0
  cart_viscous_friction_ns_per_m: 200.0
  rope_damping_nms_per_rad: 28.3
  coulomb_static_n: 150.0
  coulomb_sliding_n: 120.0

sensors:
  cart_position: {noise_std: 0.0, resolution: 1.0e-5, delay_samples: 0}
  cart_velocity: {noise_std: 1.0e-3, resolution: 0.0, delay_samples: 0}
  theta: {noise_std: 3.49e-4, resolution: 1.745e-4, delay_samples: 10}

scenario:
  seed: 1
  duration_s: 18.0
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 1.4}
    - {direction: forward, press_s: 2.2, release_s: 2.5}
    - {direction: backward, press_s: 3.5, release_s: 4.1}
    - {direction: forward, press_s: 5.0, release_s: 5.2}
    - {direction: backward, press_s: 6.3, release_s: 6.8}
    - {direction: forward, press_s: 7.8, release_s: 8.4}
  disturbances: []
