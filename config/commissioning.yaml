# antiswayd: the CAN side of a real crane (sections can, drive, inclinometer, buttons).
# A template: every key is shown with its default; replace the identities with your devices'
# nameplate values. Times the object dictionary holds in milliseconds say _ms; all else is SI.
# Integers CANopen writes in hex (identity, COB-IDs) may be given as 0x... or in decimal.
# `antiswayd --config FILE --check-config` reports every error with file:line:key, and the bus load.
#
# Commissioning (SDO, per node, at start-up): NMT pre-operational, identity check 0x1018,
# values read back (rated torque 0x6076, resolution 0x6000, where from_device), PDO mapping with
# synchronous transmission (type 1, every SYNC), heartbeat producer 0x1017 and the node's
# consumer entry for the master 0x1016:01, the drive's mode 0x6060 (checked in 0x6061), NMT start.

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
