# antiswayd: the daemon's configuration (install as /etc/antisway/antiswayd.yaml).
# A commented template: every key with its default. Units are SI unless the key says otherwise
# (_ms for the times the CANopen object dictionary holds in milliseconds). Check a file with
#   antiswayd --config FILE --check-config
# which lists every error with file:line:column:key, and on success what the file implies
# (pendulum period, discrete model poles, bus load, MPC budget). README.md documents each key.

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
  scheme: antisway                      # antisway (the default) | mpc-pid (the paper) | mpc | zv-pid | pid
  velocity_reference: per-period        # per-period (the paper) | per-substep

antisway:                               # controller.scheme: antisway only (README, "The antisway scheme")
  compensate_disturbance: true          # cancel the estimator's unmodelled force d in the 1 kHz loop
  disturbance_share_max: 0.5            # ... limited to this share of the force limit (0-1)
  disturbance_filter_s: 0.0             # low-pass on d; 0: the velocity loop's own M / kp
  stop_swing_weight: 1.0                # q: the stop weighs the swing as q times a payload-speed error
  stop_terminal_share: 1.0              # the stopping plan's terminal penalty at this share of N_P
  stop_terminal_weight: 1.0             # ... worth this many times N_P stages
  timed_stop: true                      # at the release, plan a stop that ends swing-free at a set time
  stop_force_share: 0.8                 # ... the shortest such stop with this share of the force limit
  stop_time_periods: 0.0                # ... or this fixed time in pendulum periods (0: the rule)
  timed_stop_weight: 10.0               # ... its terminal penalty, times N_P stages
  estimate_theta_bias: true             # estimate and remove the inclinometer's slow bias
  theta_bias_max_deg: 5.7296            # the largest bias accepted while the load swings
  adapt_rope_length: true               # plan with the rope length found from the swing
  rope_update_share: 0.05               # ... once it is this share off the model
  at_rest:                              # the hold at rest; the supervisor's release and controlled stop end on it
    cart_speed_mps: 0.01                #   cart under this speed
    swing_m: 0.005                      #   and the load's swing amplitude under this
    hold_after_s: 0.25                  #   both for this long
    release_swing_factor: 2.0           #   the hold ends when the swing grows past swing_m times this, or on a press

estimator:                              # Kalman filter (crane-scenario --estimator), matched to sensors:
  cart_position_noise_m: 3.0e-6         #   sqrt(noise^2 + resolution^2 / 12) of each channel
  cart_velocity_noise_mps: 1.0e-3
  theta_noise_rad: 3.6e-4
  theta_delay_steps: 10                 #   the inclinometer's delay in PID periods
  force_noise_n: 50.0                   # unmodelled force (friction, disturbance), N
  force_drift_n_per_sqrt_s: 3000.0      # random walk of the estimated unmodelled force
  theta_accel_noise_rad_s2: 0.05        # process noise on the sway acceleration

can:
  interface: can0                       # SocketCAN interface (ip link set can0 up type can bitrate 1000000)
  bitrate_bps: 1000000                  # the interface's bit rate; used for the bus-load estimate
  sync_period_s: 0.001                  # SYNC 0x080 every control cycle (= pid.period_s)
  master_node_id: 127                   # the daemon's own node id: its heartbeat is 0x700 + id
  master_heartbeat_ms: 100              # the daemon's heartbeat period (0 = none)
  sdo_timeout_s: 0.2                    # SDO response timeout during commissioning

drive:                                  # CiA 402 servo drive moving the cart
  node_id: 1
  identity:                             # 0x1018; commissioning stops on a mismatch, naming both values
    vendor_id: 0x00000000               # 0x1018:01 (CiA-assigned vendor id)
    product_code: 0x00000000            # 0x1018:02
    # revision: 0x00010000              # 0x1018:03, checked only if given
  heartbeat_producer_ms: 100            # written to 0x1017
  heartbeat_timeout_ms: 250             # the daemon's consumer time for this heartbeat (> producer; 0 = not watched)
  master_heartbeat_timeout_ms: 250      # 0x1016:01: the drive stops by itself when the daemon is silent this long (> can.master_heartbeat_ms; 0 = off)
  mode: torque                          # torque (CST, 0x6060 = 10) | velocity (CSV, 9: the drive's own velocity loop + torque offset)
  clear_halt_before_mode_change: true   # clear controlword bit 8 before writing 0x6060 (some drives need it)
  tpdo1_cob_id: 0x181                   # statusword 0x6041 + velocity actual 0x606C (default 0x180 + node_id)
  tpdo2_cob_id: 0x281                   # position actual 0x6064 + torque actual 0x6077 (default 0x280 + node_id)
  rpdo1_cob_id: 0x201                   # controlword 0x6040 + target torque 0x6071, or target velocity 0x60FF + torque offset 0x60B2 (default 0x200 + node_id)
  rpdo1_deadline_ms: 50                 # 0x1400:05, RPDO1's event timer = deadline (CiA 301): no RPDO1 this long and the drive
                                        #   reacts as to a lost connection (0x6007, usually quick stop); > 2 SYNC periods; 0 = not
                                        #   written. Given here, a drive without the object fails commissioning: set 0 for such a drive
  # max_profile_velocity_mps: 1.44      # 0x607F in drive velocity units; default 1.2 x the larger |limits.cart_velocity_*_mps|,
                                        #   tried (a warning if the drive lacks it); given here: written, read back, required
  # max_motor_speed_mps: 1.44           # 0x6080, written as motor rpm (cart speed * gear_ratio * 60 / (2 pi wheel_radius_m)); same default
  # max_torque_permille: 1000           # 0x6072, per mille of 0x6076; written only when given
  scaling:                              # drive units <-> SI; give counts_per_metre OR counts_per_motor_revolution
    # counts_per_metre: 130380.0        # encoder counts per metre of cart travel
    counts_per_motor_revolution: 4096   # encoder counts per motor revolution (0x608F)
    gear_ratio: 10.0                    # motor revolutions per wheel revolution (0x6091); also for force <-> torque
    wheel_radius_m: 0.05                # drive wheel or pinion radius; also for force <-> torque
    velocity_unit_counts_per_s: 1.0     # one unit of 0x606C / 0x60FF in counts/s
    rated_torque_mnm: from_device       # 0x6076 in mNm (torques are per mille of it): from_device reads it, or a number
    gear_efficiency: 1.0                # (0, 1]: force = efficiency * torque * gear_ratio / wheel_radius_m
    invert_direction: false             # true when the drive's positive direction moves the cart towards -x

inclinometer:                           # CiA 410 inclinometer on the rope, measuring the sway angle
  node_id: 2
  identity:
    vendor_id: 0x00000000
    product_code: 0x00000000
  heartbeat_producer_ms: 100
  heartbeat_timeout_ms: 250
  master_heartbeat_timeout_ms: 0        # 0x1016:01 (0 = the inclinometer does not watch the daemon)
  tpdo1_cob_id: 0x182                   # slope 0x6010, INTEGER16 (default 0x180 + node_id)
  resolution_mdeg: from_device          # 0x6000 in 0.001 deg (10 = 0.01 deg per count): from_device reads it, or a number
  mounting_offset_deg: 0.0              # angle = sign * slope - offset, in [-90, 90]
  invert_sign: false                    # true when the sensor's positive slope is the plant's negative theta
  stale_after_s: 0.02                   # no slope for this long: the angle is stale (> can.sync_period_s)
  max_abs_angle_deg: 28.65               # |angle| beyond this is out of range (0.5 rad), in (0, 90]

buttons:                                # the operator's forward and backward buttons; both at once read as none
  source: can                           # can (CiA 401 I/O module) | gpio (lines of a GPIO chip, libgpiod)
  can:                                  # CiA 401 I/O module, used with source: can
    node_id: 3
    identity:
      vendor_id: 0x00000000
      product_code: 0x00000000
    heartbeat_producer_ms: 100
    heartbeat_timeout_ms: 250
    master_heartbeat_timeout_ms: 0
    tpdo1_cob_id: 0x183                 # digital inputs 0x6000:01, one byte (default 0x180 + node_id)
    forward_bit: 0                      # bit 0..7 of that byte
    backward_bit: 1
    active_low: false                   # true: a pressed button reads 0
    debounce_samples: 3                 # equal samples (one per PDO, i.e. per SYNC) before a change counts
    stale_after_s: 0.1                  # no PDO for this long: buttons read released (0 = never)
  gpio:                                 # used with source: gpio; sampled once per control cycle
    chip: gpiochip0                     # as gpiod_chip_open_by_name takes it
    forward_line: 0                     # line offsets on that chip, distinct
    backward_line: 1
    active_low: true                    # buttons to ground with pull-ups
    debounce_samples: 5                 # equal samples (one per cycle) before a change counts
    consumer: antisway                  # label of the requested lines (gpioinfo)

rt:                                     # threads (the daemon warns once and runs best-effort without permission)
  loop_priority: 80                     # SCHED_FIFO priority of the 1 kHz loop
  mpc_priority: 70                      # of the MPC thread; must be below loop_priority
  loop_cpu: 1                           # CPU the loop is pinned to (-1: not pinned)
  mpc_cpu: 0
  lock_memory: true                     # mlockall + pre-faulted stacks
  overrun_fault_count: 20               # this many loop overruns ...
  overrun_window_s: 1.0                 # ... within this window is a fault

safety:
  max_plan_age_periods: 3               # MPC periods the shifted previous plan may stand in, then a controlled stop
  ipopt_deadline_s: 0.020               # with mpc.solver ipopt: a slower solve is discarded
  stop_max_duration_s: 10.0             # a controlled stop that takes longer ends in quick stop
  # The drive's CiA 402 sequences, in seconds whatever the cycle; a wait that runs out names the
  # state it waited for and the statusword last seen (a drive that answers late needs more):
  enable_timeout_s: 2.0                 # after commissioning (or fault-reset) the whole enable sequence, fault resets included
  enable_step_timeout_s: 1.0            # each state on the way (Switch on disabled, Ready to switch on, ...) gives way within this
  fault_reset_low_s: 0.01               # controlword bit 7 low at least this long before each reset edge
  fault_reset_timeout_s: 0.5            # bit 7 then held high until the drive leaves Fault, at most this
  fault_reset_attempts: 3               # reset edges before the fault counts as persisting
  quick_stop_timeout_s: 5.0             # a stop that falls back to the drive's quick stop: at most this long, then voltage off
  disable_timeout_s: 1.0                # disable voltage: the drive must leave Operation enabled / Quick stop active within this, else fault
  at_rest_sway_deg: 2.0                 # a stopped load whose sway amplitude is below this counts as at rest
  at_rest_velocity_mps: 0.01            # and the cart below this speed
  # Inclinometer silent, frozen or out of range: zv_open_loop = the operator finishes the motion on
  # the ramped, ZV-shaped open-loop reference (status and log say DEGRADED); controlled_stop = stop
  # on that reference, then the drive is disabled until `antiswayctl fault-reset`.
  on_inclinometer_fault: zv_open_loop
  degraded_acceleration_mps2: 1.5       # ramp of the open-loop reference (also used when the MPC fails)
  inclinometer_frozen_after_s: 0.2      # frozen: the value unchanged this long ...
  inclinometer_frozen_velocity_change_mps: 0.1  # ... while the cart speed changed by this much
  fault_quick_stop_timeout_s: 5.0       # on a fault the drive's quick stop runs at most this long, then voltage off
  bus_recovery_first_s: 0.1             # bus-off: first recovery attempt after this, then doubling ...
  bus_recovery_max_s: 5.0               # ... up to this interval
  overspeed_margin_mps: 0.1             # measured cart speed beyond limits.cart_velocity_* by more
  overspeed_hold_s: 0.005               #   than this, this long: fault, the drive's quick stop
  # drive_feedback_stale_s: 0.020       # drive enabled, no TPDO1 for this long and as many SYNCs: fault (> 2 SYNC periods; 0: the heartbeat alone). Not given: 20 SYNC periods

logging:
  level: info                           # trace | debug | info | warn | error (to the journal via stderr)

trace:
  ring_seconds: 120                     # how far back `antiswayctl trace --seconds N` reaches

control:
  socket: /run/antisway/antiswayd.sock  # antiswayctl's Unix socket (systemd RuntimeDirectory=antisway)
  group: antisway                       # the socket is 0660 for this group
