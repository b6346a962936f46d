# The slave's axes (libs/axes, libs/canopen): two CiA 402 stepper drives on a CAN bus, the
# push-pull axis on a ball screw and the rotation axis on a pulley, and the wire clamp's relay
# on a digital output of one drive. Every value is required; an unknown key is an error.
# Override any value with --set section.key=value (e.g. --set push_pull.node_id=3).

bus:
  # SocketCAN interface of the drives: can0 on the control terminal (USB/PCIe adapter),
  # vcan0 on a bench or in the test guest. endoservo-axes --bus overrides it.
  interface: can0

canopen:
  # The terminal's own node id (its heartbeat is 0x700 + id). 127 is the top of the range,
  # kept free by the drives' default ids (1, 2), so it never collides with a drive.
  # Range 1..127.
  terminal_node_id: 127
  # The terminal's heartbeat period. The drives watch it (0x1016) and stop when
  # heartbeat_missed_periods of them are missing: 3 x 50 ms = 150 ms without the terminal
  # stops the robot, well within one operator reaction time.
  # Range 1..10000.
  terminal_heartbeat_period_ms: 50
  # The drives' heartbeat period (written to 0x1017 of each drive).
  # Range 1..10000.
  drive_heartbeat_period_ms: 50
  # A node (drive or terminal) is lost after this many missed heartbeat periods: one missed
  # frame on a loaded bus is tolerated, three are not (150 ms).
  # Range 2..20.
  heartbeat_missed_periods: 3
  # The drives send their TPDOs (statusword; position + velocity) on change and at least this
  # often (0x1800/0x1801 sub 5): 20 ms, under the 33 ms of a 30 fps camera frame.
  # Range 1..1000.
  tpdo_event_timer_ms: 20
  # An operational drive whose TPDOs stop for this many event periods (100 ms) is lost even if
  # its heartbeat goes on: the master must never command motion it cannot see.
  # Range 2..50.
  tpdo_missed_periods: 5
  # An SDO answer takes < 1 ms on a real drive; 200 ms covers a drive busy with a flash write
  # and a heavily loaded test machine.
  # Range 1..10000.
  sdo_timeout_ms: 200
  # Boot-up after NMT reset communication: drives answer in tens of ms; 3 s allows a drive
  # that is still powering up.
  # Range 1..60000.
  boot_timeout_ms: 3000
  # A frame must find room in the transmit queue within this; longer means the bus is
  # saturated or the adapter stuck, which is a bus fault.
  # Range 0..1000.
  send_timeout_ms: 5
  # CiA 402 transitions (enable, fault reset) answer within a few ms; 1 s is a clear failure.
  # Range 1..60000.
  state_timeout_ms: 1000
  # Cap of the time step the acceleration limit uses between two commands: after a pause, the
  # next command may only change the velocity by max_acceleration x 20 ms (2 control periods).
  # Range 1..1000.
  max_command_interval_ms: 20

push_pull:
  # Node id of the push-pull drive (set on the drive by its DIP switches or LSS).
  # Range 1..127.
  node_id: 1
  # Ball screw lead: 2 mm of carriage travel per motor revolution (fine lead for 0.01 mm
  # resolution with microstepping).
  lead_mm_per_rev: 2.0
  # 1.8 deg hybrid stepper: 200 full steps per revolution.
  # Range 1..100000.
  motor_steps_per_rev: 200
  # Drive microstep setting: 16 -> 3200 increments/rev -> 1600 increments/mm.
  # Range 1..1024.
  microsteps: 16
  # Wiring direction: true when a positive drive velocity pulls the wire back.
  inverted: false
  # Last line behind the supervisor's 10 mm/s cap (config/supervisor.yaml): never faster.
  max_velocity_mm_s: 12.0
  # 0 -> 10 mm/s in 0.2 s: fast enough for teleop, gentle on the wire in the introducer.
  max_acceleration_mm_s2: 50.0
  # Quick stop ramp (0x6085): 10 mm/s stops in 50 ms (0.25 mm), within the stepper's torque.
  quick_stop_deceleration_mm_s2: 200.0
  # Carriage travel: 0 = fully retracted at power-up, 250 mm the ball screw's usable length;
  # the supervisor stops at 0..250, these 2 mm of margin are the last line before the stops.
  travel_min_mm: -2.0
  travel_max_mm: 252.0

rotation:
  # Range 1..127.
  node_id: 2
  # Motor revolutions per output (wire) revolution: 40-tooth pulley on the wire, 20 on the
  # motor.
  pulley_ratio: 2.0
  # Range 1..100000.
  motor_steps_per_rev: 200
  # 16 microsteps -> 3200 increments per motor rev -> 17.8 increments per output degree.
  # Range 1..1024.
  microsteps: 16
  inverted: false
  # Last line behind the supervisor's 180 deg/s: one output turn per second.
  max_velocity_deg_s: 360.0
  # 0 -> 180 deg/s in 0.25 s.
  max_acceleration_deg_s2: 720.0
  # Quick stop ramp: 180 deg/s stops in 50 ms.
  quick_stop_deceleration_deg_s2: 3600.0
  # The wire twists in the introducer beyond three turns either way (supervisor: +-1080 deg);
  # a few degrees of margin for the last line.
  travel_min_deg: -1100.0
  travel_max_deg: 1100.0

clamp:
  # The drive whose digital outputs (0x60FE) switch the clamp relay.
  # Range 1..127.
  node_id: 1
  # Output bit of 0x60FE:1 wired to the relay (bits 16..31 are the drive's own outputs in
  # CiA 402; bit 16 = output 1). Set = relay energised = clamp closed on the wire.
  # Range 0..31.
  output_bit: 16
