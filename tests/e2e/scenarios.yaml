# Master scripts of the end-to-end scenarios (tests/e2e), read with sim::MasterScript.
scenarios:
  auto:
    description: "the operator presses the dead-man and asks for auto, and holds it"
    segments:
      - {duration_s: 0.5, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 120.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true, mode: auto}
  teleop_scaling:
    description: "teleop at 4 mm/s and 20 deg/s, then far beyond the supervisor's caps"
    segments:
      - {duration_s: 0.5, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 20.0, deadman: true}
      - {duration_s: 2.0, push_mm_s: 30.0, rotate_deg_s: -400.0, deadman: true}
  push_into_dead_end:
    description: "teleop at the supervisor's cap straight into the end of the upper branch"
    segments:
      - {duration_s: 0.5, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 40.0, push_mm_s: 20.0, rotate_deg_s: 0.0, deadman: true}
