rt:
  loop_priority: 90
  mpc_priority: 95
