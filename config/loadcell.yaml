# The slave's load cell (endoservo-loadcell, libs/loadcell): the proximal force on the wire,
# read from a CANopen amplifier on the terminal's CAN bus, published as force_reading_t.
# Every value is required; an unknown key is an error. Override with --set loadcell.key=value.

loadcell:
  # The terminal's CAN bus (config/axes.yaml bus.interface).
  bus: can0
  # The amplifier's node id (1 and 2 are the drives, 4 the brake's I/O module).
  # Range 1..127.
  node_id: 3
  # cia404: a measuring amplifier (process value 0x9130 + status 0x6150 in TPDO1, autozero);
  # cia401: an analogue input of a generic I/O module (0x6401 sub channel in TPDO2).
  source: cia404
  # cia401 only: the analogue input wired to the cell's amplifier.
  channel: 1
  # Scaling: the amplifier reports mN (0.001 N per count) for a 5 N cell.
  newtons_per_count: 0.001
  # +1: compression (the wire resisting the advance) reads positive, as force_reading_t says.
  sign: 1
  # The cell's measuring range: a reading beyond it is STATUS_OVERRANGE (and clipped), which
  # the supervisor treats as a sensor fault. 5 N, over three times the 1.5 N hard limit.
  # Range 0.01..1000.
  range_n: 5.0
  # Zero the cell (amplifier autozero) at start, with nothing touching the wire.
  tare_at_start: true
  # The amplifier's sample period (TPDO1 event timer): 1 ms = 1 kHz, twice the 500 Hz the
  # supervisor's force checks want (the robot needs 1 or 2; up to 10 is accepted for the
  # emulated test guest).
  # Range 1..10.
  tpdo_period_ms: 1
  # Named limit: no sample for 20 ms (20 periods) is a silent amplifier: STATUS_DISCONNECTED,
  # published at the sample rate, never a zero force. Far under the supervisor's 100 ms.
  # Range 2..1000.
  silence_timeout_ms: 20
  # An SDO answer takes < 1 ms on a real amplifier; 200 ms covers a loaded machine.
  # Range 1..10000.
  sdo_timeout_ms: 200
