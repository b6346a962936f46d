# The master's MR-fluid brake (endoservo-brake, libs/brake): rendered from the terminal's
# force_feedback_t through an analogue output of a CiA 401 I/O module on the terminal's CAN bus.
# Every value is required; an unknown key is an error. Override with --set brake.key=value.

brake:
  # The terminal's CAN bus (config/axes.yaml bus.interface): the drives, the load-cell
  # amplifier and the I/O module share it.
  bus: can0
  # The I/O module's node id (its rotary switches). 1 and 2 are the drives, 3 the load cell.
  # Range 1..127.
  module_node_id: 4
  # This process's own heartbeat id; the module watches it (0x1016) and puts the brake to the
  # safe level when it stops. 126: beside the terminal's 127, free of device ids.
  # Range 1..127.
  own_node_id: 126
  # The analogue output (0x6411 sub channel) wired to the brake's current driver.
  channel: 1
  # Output value at resistance level 0 and 1. The module's 0..10 V output is 0..32767; the
  # driver gives 0..2 A into the coil for 0..10 V.
  output_at_level_0: 0
  output_at_level_1: 32767
  # The level when the terminal's feedback stops: 0 (the brake's off-state drag), so the hand
  # is never held by a force nobody measures.
  # Range 0..1.
  safe_level: 0.0
  # Watchdog: force_feedback_t comes with every force reading (>= 500 Hz); 50 ms without one
  # is a dead terminal or load cell.
  # Range 5..5000.
  feedback_timeout_ms: 50
  # RPDO2 to the module: 100 Hz is beyond the brake's own bandwidth (MR fluid ~10 ms).
  # Range 1..1000.
  write_rate_hz: 100
  # Our heartbeat, and how long the module waits for it before the safe output (3 periods).
  # Range 10..5000.
  heartbeat_period_ms: 50
  # Range 20..60000.
  module_heartbeat_timeout_ms: 150
  # An SDO answer takes < 1 ms on a real module; 200 ms covers a loaded machine.
  # Range 1..10000.
  sdo_timeout_ms: 200
