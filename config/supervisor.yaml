# Safety supervisor limits (libs/supervisor). Every value is required; an unknown key is an
# error. The servo app steps the supervisor once per control period (config/servo.yaml,
# servo.control_period_ms); every stop below takes effect in the period that sees the cause.
supervisor:
  # The master console sends commands at 100 Hz; 10 missed commands mean the link or the
  # console is gone, and the wire must not keep moving on the last velocity.
  master_timeout_ms: 100
  # At 30 fps a frame arrives every 33 ms; four missed frames (the X-ray paused, the camera
  # died) leave the servo blind, so auto stops.
  frame_timeout_ms: 150
  # Same budget for tip tracks: the tracker must keep up with the frames.
  track_timeout_ms: 150
  # The load cell is read at >= 100 Hz; without a fresh force the hard limit cannot be enforced,
  # so teleop and auto stop after 10 missed readings.
  force_timeout_ms: 100
  # Proximal force while navigating: friction grows with the inserted length and the path's
  # turning, to ~0.6-0.9 N at the end of a 200 mm route through four bends (the phantom of the
  # paper, config/sim.yaml). Above the warning force the advance slows linearly down to
  # force_min_speed_scale at the hard limit, so the operator feels it coming.
  # Range 0.001..50.
  force_warning_n: 1.0
  # At the hard limit the robot stops and latches a fault: a tip pressed into a wall (or a
  # dead end) shows a sharp rise on top of the friction; 1.5 N stays well under the ~2-4 N
  # reported for vessel perforation by a guidewire tip.
  # Range 0.001..50.
  force_hard_limit_n: 1.5
  # Slowest fraction of the commanded speed just below the hard limit (never zero: the operator
  # must still be able to finish a gentle push past a narrowing).
  # Range 0.01..1.
  force_min_speed_scale: 0.2
  # After an over-force stop, pull the wire back a little to unload the wall.
  retract_enabled: true
  # 2 mm/s for 0.3 s = 0.6 mm: enough to unload a pressed J-tip, far less than a bend length.
  # Range 0..20.
  retract_speed_mm_s: 2.0
  # Range 0..5000.
  retract_duration_ms: 300
  # Caps for every mode (the drives' own limits in config/axes.yaml are the last line):
  # 10 mm/s is a fast but manual advance speed; 180 deg/s half a turn per second.
  # Range 0.01..100.
  max_push_mm_s: 10.0
  # Range 0.01..1000.
  max_rotation_deg_s: 180.0
  # Push-pull travel of the slave's carriage: 0 = fully retracted, 250 mm = end of the phantom
  # and of the ball screw (keep a few mm of margin from the mechanical stops).
  # Range -1000..1000.
  travel_push_min_mm: 0.0
  # Range -1000..1000.
  travel_push_max_mm: 250.0
  # The wire twists in the introducer if turned too far one way; three turns either side.
  # Range -36000..36000.
  travel_rotation_min_deg: -1080.0
  # Range -36000..36000.
  travel_rotation_max_deg: 1080.0
  # Master-to-slave scaling in teleop: the master's handle moves 2 mm per 1 mm of wire (finer
  # control); rotation is 1:1 so the operator's twist feels natural.
  # Range 0.01..10.
  teleop_push_scale: 0.5
  # Range 0.01..10.
  teleop_rotation_scale: 1.0
  # The master link (docs/messaging.md, "Link latency"): a master command's one-way delay is
  # its arrival at the terminal minus the master's own stamp (its sample time), on clocks kept
  # in step by chrony or PTP across the lab's hosts. Above the warning delay teleop and auto
  # go on and the operator is warned (servo status, live view): 100 ms of one-way delay is
  # felt at the handles but still steerable.
  # Range 1..10000 ms, below link_delay_limit_ms.
  link_delay_warning_ms: 100
  # Above this delay teleop and auto hold (reason LINK_LATENCY) in the period that sees the
  # late command: a study of neurovascular teleoperation found 250 ms still acceptable with a
  # robot and the most dangerous uncontrolled moves at 450 ms and above.
  # Range 1..10000 ms, above link_delay_warning_ms.
  link_delay_limit_ms: 250
