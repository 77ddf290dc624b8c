# The paper's lab crane without Coulomb friction (the low end of the friction range, 0 % of
# the cart's weight; the paper's 150 N is about 30 %). Everything else as paper-lab-crane, without the push.
# Every key is documented in README.md; the controller runs with tuning: auto (no per-case gains).

description: >-
  The paper's lab crane with no Coulomb friction: the low end of the friction range.

model:                                  # what the controller is told
  cart_mass_kg: 38.0
  payload_mass_kg: 10.0
  rope_length_m: 1.5
  cart_viscous_friction_ns_per_m: 20.0
  rope_damping_nms_per_rad: 0.1

limits:
  force_max_n: 1000.0
  force_min_n: -1000.0
  cart_velocity_max_mps: 1.2
  cart_velocity_min_mps: -1.2

reference:
  speed_mps: 1.0                        # alpha

controller:
  tuning: auto

estimator:                              # matched to the sensors' datasheet values
  cart_position_noise_m: 3.0e-6
  cart_velocity_noise_mps: 1.0e-3
  theta_noise_rad: 3.6e-4
  theta_delay_steps: 10

plant:                                  # the simulated crane (the truth)
  cart_mass_kg: 49.4
  payload_mass_kg: 10.0
  rope_length_m: 1.5
  cart_viscous_friction_ns_per_m: 10.0
  rope_damping_nms_per_rad: 0.1
  coulomb_static_n: 0.0
  coulomb_sliding_n: 0.0

sensors:
  cart_position: {noise_std: 0.0, resolution: 1.0e-5, delay_samples: 0}
  cart_velocity: {noise_std: 1.0e-3, resolution: 0.0, delay_samples: 0}
  theta: {noise_std: 3.49e-4, resolution: 1.745e-4, delay_samples: 10}

scenario:
  seed: 1
  duration_s: 12.0
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 6.0}
  disturbances: []
