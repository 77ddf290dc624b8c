# The 1 t workshop crane lowering its load from 1 m to 4 m of rope during the stop: the same
# press as workshop-1t-long-rope (its fixed-rope counterpart at the rope where the lowering
# ends), the hoist's down button pressed at the release and held until the soft limit at 4 m
# stops it (about 16.7 s). The controller is told the rope the hoist measures; it starts
# configured for 1 m.
# Every key is documented in README.md; the controller runs with tuning: auto (no per-case gains).

description: >-
  1 t workshop crane lowering 1 m -> 4 m of rope at 0.5 m/s from the release of an 8 s press.

model:                                  # what the controller is told
  cart_mass_kg: 300.0
  payload_mass_kg: 1000.0
  rope_length_m: 1.0
  cart_viscous_friction_ns_per_m: 200.0
  rope_damping_nms_per_rad: 43.6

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
  rope_length_m: 1.0
  cart_viscous_friction_ns_per_m: 200.0
  rope_damping_nms_per_rad: 43.6
  coulomb_static_n: 150.0
  coulomb_sliding_n: 120.0
  hoist:                                # the hoist drive (the rope the controller is told)
    min_rope_length_m: 1.0              # the soft limits: the hoist reference stops at them
    max_rope_length_m: 4.0
    max_speed_mps: 0.5
    max_accel_mps2: 0.5
    tuned_mass_kg: 1050.0               # payload and drum
    max_force_n: 20000.0
    drum_mass_kg: 50.0

sensors:
  cart_position: {noise_std: 0.0, resolution: 1.0e-5, delay_samples: 0}
  cart_velocity: {noise_std: 1.0e-3, resolution: 0.0, delay_samples: 0}
  theta: {noise_std: 3.49e-4, resolution: 1.745e-4, delay_samples: 10}

scenario:
  seed: 1
  duration_s: 26.0
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 9.0}
    - {axis: hoist, direction: down, press_s: 9.0, release_s: 18.0}
  disturbances: []
