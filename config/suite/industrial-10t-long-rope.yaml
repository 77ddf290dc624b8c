# The 10 t industrial crane with the hook low: 12 m rope (period 7.0 s, the longest of the
# suite). One long press of 12 s.
# Every key is documented in README.md; the controller runs with tuning: auto (no per-case gains).

description: >-
  10 t industrial crane with the load low: 12 m rope (7 s period), one 12 s press.

model:                                  # what the controller is told
  cart_mass_kg: 2500.0
  payload_mass_kg: 10000.0
  rope_length_m: 12.0
  cart_viscous_friction_ns_per_m: 1500.0
  rope_damping_nms_per_rad: 2265.5

limits:
  force_max_n: 20000.0
  force_min_n: -20000.0
  cart_velocity_max_mps: 1.2
  cart_velocity_min_mps: -1.2

reference:
  speed_mps: 1.0                        # alpha

controller:
  tuning: auto

estimator:                              # matched to the sensors' datasheet values
  cart_position_noise_m: 2.9e-6
  cart_velocity_noise_mps: 1.0e-3
  theta_noise_rad: 3.53e-4
  theta_delay_steps: 10

plant:                                  # the simulated crane (the truth)
  cart_mass_kg: 2500.0
  payload_mass_kg: 10000.0
  rope_length_m: 12.0
  cart_viscous_friction_ns_per_m: 1500.0
  rope_damping_nms_per_rad: 2265.5
  coulomb_static_n: 1200.0
  coulomb_sliding_n: 1000.0

sensors:
  cart_position: {noise_std: 0.0, resolution: 1.0e-5, delay_samples: 0}
  cart_velocity: {noise_std: 1.0e-3, resolution: 0.0, delay_samples: 0}
  theta: {noise_std: 3.49e-4, resolution: 1.745e-4, delay_samples: 10}

scenario:
  seed: 1
  duration_s: 30.0
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 13.0}
  disturbances: []
