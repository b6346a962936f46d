# The master console's script for the multi-host test (scripts/multihost.sh): the simulator's
# scripted master (endoservo-sim --script this --scenario multihost --publish-master). Each
# netem case is a dead-man release (the supervisor holds) and a fresh press (teleop resumes),
# so that every case starts from a press whose way to the drives' RPDOs is timed; the lab
# script changes the master's link at the times noted here (seconds from the master's start).
scenarios:
  multihost:
    description: "teleop across the lab's hosts, one press per netem case"
    segments:
      # 0-10 s: asks for teleop with the dead-man released: the terminal arms the drives (and
      # the lab script, which the emulated guest may leave unscheduled for seconds while the
      # hosts' processes load, catches up with the master's start).
      - {duration_s: 10.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      # delay 0: link set at 10.0, press 10.6-13.6
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # delay 50 ms: set at 13.6, press 14.2-17.2
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # delay 150 ms: set at 17.2, press 17.8-20.8
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # delay 300 ms: 150 ms from 17.2, press 21.4-24.4, 300 ms from 22.4 while pressed
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # loss 1 %: set at 24.4, press 25.0-28.0
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      # loss 5 %: set at 28.0, press 28.6-31.6
      - {duration_s: 0.6, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 3.0, push_mm_s: 4.0, rotate_deg_s: 0.0, deadman: true}
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: hold}
