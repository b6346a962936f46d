# endoservo-sim: the simulated slave side (phantom, wire, load cell, frames, virtual drives).
# Every key is required (a missing or misspelt key is an error); override any with
# --set section.key=value.
sim:
  phantom: paper_cerebral.yaml   # a file of config/phantoms/, or a path
  route: task_a                  # route reported at start-up: a named route or a branch end
  seed: 1                        # fixes noise, wire wander and force noise: equal seeds, equal runs
  width_px: 1024                 # frame size; the phantom's view is fitted into it
  height_px: 1024
  frame_rate_hz: 30.0            # frames published per second (a fluoroscope runs 7.5-30)
  physics_rate_hz: 200.0         # wire and force model steps per second (force sampled at this rate)
  force_rate_hz: 100.0           # load-cell readings published per second (a typical amplifier rate)
  duration_s: 0.0                # stop after this long; 0 = run until SIGINT/SIGTERM
  bus: none                      # CAN interface hosting the virtual drives (vcan0, can0), or none:
                                 # then the scripted master velocities move the axes directly
  scenario: none                 # a scenario of `scenarios:` below to publish as master commands
  publish_master: false          # publish the scenario on the master_command channel
  follow_axis_state: false       # with bus none: true = the wire follows the drives' measured
                                 # positions (mm, deg) on the axis_state channel, as a lab's image
                                 # host sees the wire the robot moved; false = the script moves it
  master_rate_hz: 100.0          # master commands per second (the paper's master samples ~100 Hz)

wire:
  tip_length_mm: 4.0             # J hook length of a 0.035" wire (3-6 mm) (range 0.5..30)
  # Range 0..120.
  tip_bend_deg: 60.0
  diameter_mm: 0.9               # 0.035" = 0.89 mm (range 0.1..3)
  # Range 0..0.95.
  straight_cos_max: 0.3          # |cos(rotation)| below: the tip points out of plane, goes straight
  # Range 0..1.
  side_entry_cos_min: 0.9        # a side-wall aneurysm catches a tip pointing at it this squarely
  outer_wall_curvature_rad_mm: 0.05  # bend of 20 mm radius: the wire lies on the outer wall
  wobble_fraction: 0.3           # lateral wander in straight parts, share of the play (range 0..1)
  # Range 1..1000.
  wobble_wavelength_mm: 18.0
  # Range 0..1000.
  initial_inserted_mm: 5.0       # inserted length at push-pull 0 mm: the tip just inside the entry

force:
  friction_base_n: 0.02          # introducer sheath and haemostatic valve (range 0..5)
  friction_per_mm_n: 0.0015      # wire on silicone with saline: 0.3 N over 200 mm (range 0..1)
  friction_per_turning_rad: 0.35 # capstan-like growth with the path's total turning (range 0..10)
  sliding_velocity_mm_s: 0.3     # below this the wire sticks rather than slides
  contact_stiffness_n_mm: 0.25   # buckling wire behind a stopped tip: 0.25 N per mm pushed
  contact_hardening_mm: 2.0      # doubles the rise after 2 mm: the wall pushes back harder
  noise_sd_n: 0.005              # load cell noise (a 10 N cell with a 16-bit amplifier) (range 0..1)
  # Range 0.1..1000.
  range_n: 5.0                   # measuring range; beyond it the reading is clipped and flagged

render:
  style: fluoroscopy             # fluoroscopy (grey) or camera (colour, camera on the phantom)
  contrast: none                 # live frames: none (no contrast: vessels seen on the roadmap
                                 # only, which is always filled), faint (washed out) or filled
  # Range 0..255.
  background_grey: 170.0
  # Range 0..100.
  background_variation_grey: 16.0
  # Range 0..255.
  vessel_filled_grey: 125.0
  # Range 0..255.
  vessel_faint_grey: 158.0
  # Range 0..255.
  wire_grey: 85.0
  tip_grey: 40.0                 # the radiopaque tip coil is darker than the wire (range 0..255)
  # Range 0.05..5.
  wire_width_mm: 0.9
  # Range 0.05..5.
  tip_width_mm: 1.3
  # Range 0.1..30.
  tip_marker_mm: 2.5             # radiopaque coil at the wire's end: the "tip" one sees and marks
  # Range 0..5.
  vessel_edge_mm: 0.5
  noise_sd_grey: 7.0             # quantum noise at mid grey; halved in the camera style (range 0..60)
  exposure_s: 0.015              # tip motion during a 15 ms exposure is its blur (range 0..0.5)
  # Range 0..200.
  motion_blur_max_px: 25.0
  breathing:
    period_s: 4.0                # 15 breaths a minute (range 0.1..60)
    amplitude_mm: [0.0, 2.0]     # cranio-caudal shift; a head phantom barely moves
    # Range 0..0.2.
    scale: 0.01
  distractors:
    - kind: clip                 # an aneurysm clip near the route: dark metal, not the tip
      position_mm: [60.0, 100.0]
      # Range -360..360.
      angle_deg: 30.0
      # Range 1..500.
      length_mm: 7.0
    - kind: lead_wire            # a wire whose end looks like a tip
      position_mm: [120.0, 110.0]
      # Range -360..360.
      angle_deg: -10.0
      # Range 1..500.
      length_mm: 45.0
  # Range 0.5..50.
  tip_box_mm: 4.0                # side of the true tip box (never less than the marker needs)
  # Range 2..200.
  tip_box_min_px: 8.0

# Scripted master commands (teleoperation scenarios), published when sim.scenario names one
# and sim.publish_master is true. The paper's mean catheter speed is 0.75 cm/s = 7.5 mm/s.
scenarios:
  teleop_task_a:
    description: "teleoperation into the upper branch (task A) at the paper's 7.5 mm/s"
    segments:
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 26.0, push_mm_s: 7.5, rotate_deg_s: 0.0, deadman: true}
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: hold}
  teleop_task_b:
    description: "teleoperation into the lower branch (task B): turn the J tip by 180 deg first"
    segments:
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 2.0, push_mm_s: 0.0, rotate_deg_s: 90.0, deadman: true}
      - {duration_s: 26.0, push_mm_s: 7.5, rotate_deg_s: 0.0, deadman: true}
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: hold}
  push_to_dead_end:
    description: "keeps pushing at the end of the upper branch: the force rises sharply"
    segments:
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 32.0, push_mm_s: 7.5, rotate_deg_s: 0.0, deadman: true}
  deadman_release:
    description: "advances, releases the dead-man mid-way, presses it again"
    segments:
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 5.0, push_mm_s: 7.5, rotate_deg_s: 0.0, deadman: true}
      - {duration_s: 2.0, push_mm_s: 7.5, rotate_deg_s: 0.0, deadman: false}
      - {duration_s: 5.0, push_mm_s: 7.5, rotate_deg_s: 0.0, deadman: true}

# The closed-loop run of the simulated world with the terminal (endoservo-servo --sim): the main
# job, the end-to-end scenarios and the benchmarks.
closed_loop:
  # The phantom's route the target is on: task_a (upper branch) or task_b (lower); set by
  # ROUTE (scripts/run-main.sh) and --route.
  route: task_a
  # mm (0..100) before the branch end: reaching the target does not push into the end.
  target_before_end_mm: 8.0
  # s (0.1..3600) before the run gives up: the route is about 200 mm at the 6 mm/s push cap.
  duration_s: 150.0
  # The renderer's breathing stays on (render.breathing_*): the terminal measures the anatomy's
  # motion against the roadmap and moves the route and the target with it.
  breathing: true
  # s (0..60) the run goes on after the arrival, so that the plots show the hold.
  settle_after_arrival_s: 0.5
  # s (-1..3600; negative: never) the run goes on after a stop the operator does not resume.
  end_after_stop_s: 2.0
  # 0..1000 times the simulated operator, after a stop caused by the image (tracker low
  # confidence or lost, stale frames) or by stale master commands (a gap in the console's
  # link), releases the dead-man for 0.3 s and presses it again (the supervisor re-enters auto
  # only on a good track and fresh commands); each of those stops stays in the summary.
  operator_resumes: 20
  # 0..1000: every n-th frame goes into the LCM log (0: none), to keep the log small.
  log_frames_every: 3
  # jpeg (about 10x smaller) or raw (exact pixels: a replay through the tracker then
  # reproduces the run's commands exactly).
  log_frame_encoding: jpeg
