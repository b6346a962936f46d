# The master console (endoservo-master, libs/master): the surgeon's side. The paper's master
# measures the catheter's translation and rotation with a laser mouse's image sensor looking at
# the catheter's surface; a foot switch is the dead-man. Every value is required; an unknown key
# is an error. Override any value with --set master.key=value.

master:
  # The motion sensor: a mouse-like relative device (evdev, /dev/input/event*).
  sensor:
    # How to find it: name (as `evtest` or /proc/bus/input/devices print it), phys (the USB
    # port path, stable across identical devices), or path (e.g. a /dev/input/by-id/ link).
    match: name
    value: "endoservo master sensor"
    # Grab it exclusively (EVIOCGRAB): the desktop's cursor must not move with the catheter.
    grab: true
  # The foot switch (dead-man) and the keys: a separate device (a USB foot pedal is a keyboard),
  # or `match: sensor` for the buttons of the sensor's own device.
  switches:
    match: name
    value: "endoservo foot switch"
    grab: true
  # Which relative axis is which. The sensor's y runs along the catheter.
  push_pull_axis: REL_Y
  rotation_axis: REL_X
  # Counts per mm of surface travel: an 800 cpi sensor gives 31.5 counts/mm. Measure yours
  # with endoservo-master --calibrate push_pull --length-mm 50 (move 50 mm between a press and
  # a release of the dead-man).
  # Range 1..1000.
  push_pull_counts_per_mm: 31.5
  # Range 1..1000.
  rotation_counts_per_mm: 31.5
  # The catheter's diameter where the sensor looks at it: rotation deg = mm / (pi d) * 360.
  # 2 mm (6 F): one turn is 6.3 mm of surface.
  # Range 0.2..10.
  catheter_diameter_mm: 2.0
  # +1 / -1: which way of the sensor is "advance" and which is counter-clockwise (seen from
  # the proximal end), as mounted.
  push_pull_sign: 1
  rotation_sign: 1
  # The switches, by evdev code name (see `evtest`). The foot switch's pedal is the dead-man.
  deadman_key: KEY_B
  estop_key: KEY_ESC
  arm_key: KEY_A
  teleop_key: KEY_T
  auto_key: KEY_U
  hold_key: KEY_H
  reset_key: KEY_R
  # master_command_t rate: 200 Hz, the servo loop's own (5 ms): every period sees a fresh one,
  # and the supervisor's 100 ms staleness limit is 20 missed commands away.
  # Range 10..2000.
  publish_rate_hz: 200
  # Low-pass of the velocity: a sensor reports at 125-1000 Hz in bursts; 20 ms (4 periods)
  # smooths them without a lag the hand notices.
  # Range 0..500.
  velocity_filter_time_constant_ms: 20
  # A tapped mode key keeps asking this long, so that the servo (which reads the latest command
  # every 5 ms) sees it: 100 ms, far below a second tap.
  # Range 10..2000.
  mode_request_hold_ms: 100
  # An unplugged or missing device is looked for again this often.
  # Range 10..60000.
  reopen_interval_ms: 500
  # Faster than this is a glitch (a lifted sensor, a jump), clipped and counted; 3x the
  # supervisor's teleop limits (config/supervisor.yaml), so a real motion is never clipped.
  # Range 0.1..1000.
  max_push_pull_mm_s: 30
  # Range 1..10000.
  max_rotation_deg_s: 540
