# The master console's script for the multi-host test (scripts/multihost.sh): the simulator's
# scripted master (endoservo-sim --script this --scenario multihost --publish-master). Each
# netem case is a dead-man release (the supervisor holds) and a fresh press (teleop resumes),
# so that every case starts from a press whose way to the drives' RPDOs is timed; an auto run
# to a target comes first, on the link without netem delay; the lab
# script changes the master's link at the times noted here (seconds from the master's start).
scenarios:
  multihost:
    description: "auto, then teleop across the lab's hosts, one press per netem case"
    segments:
      # 0-10 s: asks for teleop with the dead-man released: the terminal arms the drives (and
      # the lab script, which the emulated guest may leave unscheduled for seconds while the
      # hosts' processes load, catches up with the master's start).
      - {duration_s: 10.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      # auto at delay 0: at 10.0 the operator marks the tip and clicks a target (the lab script
      # signals the image host), asks for auto with the dead-man released, then holds it and
      # asks again 12.0-24.0 while the visual servo drives the axes (the master's velocities
      # are zero). Asked in one segment after another: a request goes out in one command, and
      # the terminal reads the latest command of each period, so a request overtaken within a
      # period (the emulated guest stretches the terminal's periods) is not seen.
      - {duration_s: 0.5, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: auto}
      - {duration_s: 0.5, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: auto}
      - {duration_s: 0.5, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: auto}
      - {duration_s: 0.5, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: auto}
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true, mode: auto}
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true, mode: auto}
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true, mode: auto}
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true, mode: auto}
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true, mode: auto}
      - {duration_s: 11.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true}
      # delay 0: press 24.6-27.6, teleop asked for again with the dead-man released (in three
      # segments, for the reason above: after the arrival the hold would resume auto)
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 0.2, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # delay 50 ms: set at 27.6, press 28.2-31.2
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # delay 150 ms: set at 31.2, press 31.8-34.8
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # delay 300 ms: 150 ms from 31.2, press 35.4-38.4, 300 ms from 36.4 while pressed
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # loss 1 %: set at 38.4, press 39.0-42.0
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # loss 5 %: set at 42.0, press 42.6-45.6
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: hold}
