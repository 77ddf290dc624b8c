description: every world_reader refusal at once (hand-made)
plant:
  cart_mass_kg: -1
  rope_length_m: "long"
  coulomb_static_n: 10
  coulomb_sliding_n: 20
  max_substep_s: 1.0e-9
scenario:
  duration_s: 0
  seed: -3
  buttons:
    - {direction: sideways, press_s: 2, release_s: 1}
  disturbances:
    - {start_s: 5, end_s: 4}
sensors:
  theta: {noise_std: .nan, delay_samples: 10001}
