# crane-sim for the main job's combined run (tools/main.sh, step 5): the paper's crane
# (config/sim/paper.yaml's plant) with crane-sim's hoist, node 4, in its defaults (1.5 m of rope,
# the end stops at 0.5 and 3 m, tools/crane_sim/hoist_402.hpp). The operator travels forward from
# 1 s to 6 s and lowers the load from 4.5 s to 6.5 s, during the end of the travel and through
# the stop: about 1.5 m -> 2.5 m of rope (0.5 m/s, ramped at 0.5 m/s^2 by the daemon). The daemon
# runs config/sim/daemon-sim.yaml with a hoist section (tools/main.sh writes it).
plant:
  cart_mass_kg: 49.4
  payload_mass_kg: 10.0
  cart_viscous_friction_ns_per_m: 10.0
  rope_damping_nms_per_rad: 0.1
  coulomb_static_n: 150.0
  coulomb_sliding_n: 150.0
hoist:
  max_rope_length_m: 3.0
scenario:
  buttons:
    - {direction: forward, press_s: 1.0, release_s: 6.0}
    - {axis: hoist, direction: down, press_s: 4.5, release_s: 6.5}
  disturbances: []
