# The paper's lab crane, section V (config/paper.yaml's values): Table I model, a 49.4 kg cart
# with 10 Ns/m and 150 N Coulomb friction in the plant, button 1-6 s at 1 m/s, +500 N on the cart
# from 9 s. The reference case: the README's numbers come from this crane.
# Every key is documented in README.md; the controller runs with tuning: auto (no per-case gains).

description: >-
  The paper's lab crane (section V): 1.5 m rope, 10 kg load, 150 N Coulomb friction, one 5 s press, +500 N push from 9 s.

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
  coulomb_static_n: 150.0
  coulomb_sliding_n: 150.0

sensors:
  cart_position: {noise_std: 0.0, resolution: 1.0e-5, delay_samples: 0}
  cart_velocity: {noise_std: 1.0e-3, resolution: 0.0, delay_samples: 0}
  theta: {noise_std: 3.49e-4, resolution: 1.745e-4, delay_samples: 10}

scenario:
  seed: 1
  duration_s: 15.0
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 6.0}
  disturbances:
    - {start_s: 9.0, force_n: 500.0}
