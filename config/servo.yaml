# Visual servo (libs/servo) and the servo app (apps/endoservo-servo). Every key is required; an
# unknown key is an error. Image quantities in pixels of the tracked frames, axes in mm and deg.
servo:
  # The control law v = -lambda(|e|) J+ e (vpServo) from the tip's image error e to the axes.
  law:
    # Adaptive gain lambda(|e|) (vpAdaptiveGain; |e| = largest error component, px): strong near
    # the goal so that the last pixels close quickly, weaker far away where the Jacobian estimate
    # is least trusted. It falls from gain_at_zero to gain_at_infinity over about
    # (4.0 - 0.9) / 0.3 = 10 px, so the push stays near its cap until ~15 px from the target.
    gain_at_zero: 4.0          # 1/s, (0.001-100], >= gain_at_infinity
    gain_at_infinity: 0.9      # 1/s, [0.001-100]
    gain_slope_at_zero: 0.3    # 1/(s px), [0.0001-1000]
    # Damping rows of the damped pseudo-inverse: an axis whose image effect is smaller than
    # this is not driven hard (rotation on a straight piece barely moves the tip).
    damping_push_px_mm: 0.5        # px/mm, [0-100]
    damping_rotation_px_deg: 0.02  # px/deg, [0-100]

  # The servo's own caps, below the supervisor's 10 mm/s and 180 deg/s; every part's speeds
  # (probing, sweeps, pull back) must lie within them.
  limits:
    # 6 mm/s is a careful advance (the paper's operators average 7.5 mm/s).
    max_push_mm_s: 6.0               # mm/s, [0.01-100]
    # 150 deg/s (5 deg a frame at 30 fps) turns the J tip at a bifurcation in about a second
    # and the tracker keeps the marker.
    max_rotation_deg_s: 150.0        # deg/s, [0.01-1000]
    # Acceleration caps keep the commands smooth for the tracker (blur) and the wire (buckling).
    max_push_accel_mm_s2: 20.0       # mm/s^2, [0.01-1000]
    max_rotation_accel_deg_s2: 600.0 # deg/s^2, [0.01-100000]
    # The push's cap by the load cell's proximal force (the reading the terminal gets): full
    # up to force_slow_n, falling linearly to no forward push at force_stop_n; pulling back is
    # capped alike by the pulling force (a long tortuous path drags either way). The wire's friction reaches 0.6-0.9 N at the end of a long route through
    # four bends, so 1.0 N (the supervisor's warning level) leaves every free advance at full
    # speed. 1.35 N is 0.15 N under the supervisor's 1.5 N hard limit: a tip pressed into a
    # wall raises the force by 2.5-5 N/s at the push cap, so 0.15 N is 30-60 ms, several control
    # periods to have slowed the push, and the servo stops pushing before the fault.
    force_slow_n: 1.0                # N, [0.01-50], < force_stop_n
    force_stop_n: 1.35               # N, [0.01-50], below supervisor.force_hard_limit_n

  # Following the route.
  route:
    # The desired point lies this far ahead of the tip's projection on the route (~7 mm at
    # 6 px/mm, about two lumen widths): the tip is led along bends instead of cutting them, and
    # this error times the gain sets the cruising speed.
    lookahead_px: 40.0     # px, [0.1-1000]
    # A tip farther than this from the route has entered the wrong branch: it is led back.
    # About a vessel's width (20-26 px).
    off_route_px: 25.0     # px, [0.1-1000]
    # Arrival: within the target tolerance this long (a few frames), so that a pass-through is
    # not arrival.
    arrival_dwell_ms: 300  # ms, [0-10000]

  # The online image Jacobian (px/mm, px/deg): probing first, then Broyden.
  jacobian:
    # Probing: a short push, then a short rotation, each measuring one column. 1 mm/s and
    # 45 deg/s for 0.25 s move the tip a few pixels (1.5 px of push at 6 px/mm, three times
    # min_motion_px), far less than a bend.
    probe:
      push_mm_s: 1.0        # mm/s, [0.01-100], <= limits.max_push_mm_s
      rotation_deg_s: 45.0  # deg/s, [0.01-1000], <= limits.max_rotation_deg_s
      duration_ms: 250      # ms, [1-10000]
      # Less tip motion than this in the push probe: the tip is stuck or the tracker is not on
      # it; the probe is repeated.
      min_motion_px: 0.5    # px, [0.01-100]
      # Attempts per axis before the route fails (zero velocity, the note says why).
      max_attempts: 3       # count, [1-100]
    # Broyden rank-one update from every measured pair of (axis motion, tip motion).
    broyden:
      # Fraction of the correction applied: follows the new direction after a bifurcation within
      # a few frames while averaging the tracked tip's jitter.
      rate: 0.5                        # 1, [0.001-1]
      # An update waits until the push has moved this much since the last one: 0.3 mm is about
      # 2 px of tip motion at 6 px/mm, twice the tracked tip's jitter, so the slow push of the
      # last pixels does not learn the jitter; more would follow the turn after a bifurcation late.
      min_push_mm: 0.3                 # mm, [0.0001-100]
      # The same for the rotation (a rotation moves the tip by at most ~2 px per degree).
      min_rotation_deg: 3.0            # deg, [0.0001-360]
      # How the unexplained tip motion is shared between the columns: a push of this much weighs
      # alike with a rotation of min_rotation_deg (a push moves the tip far more per unit).
      push_unit_mm: 0.05               # mm, [0.0001-100]
      # Physical bounds of the columns' lengths: at <= 20 px/mm image scale the push column stays
      # under 50; a J tip with a few px of lateral play moves at most ~2 px per degree.
      max_push_column_px_mm: 50.0      # px/mm, [0.001-1000]
      max_rotation_column_px_deg: 2.0  # px/deg, [0.001-100]

  # The sweep at a bifurcation: the J tip is turned until it points to the chosen branch.
  bifurcation:
    # The desired point is moved this far sideways towards the chosen branch, from approach_px
    # before the bifurcation to pass_px after it.
    lateral_px: 4.0      # px, [0-100]
    approach_px: 90.0    # px, [0-1000], >= gate_px
    pass_px: 30.0        # px, [0-1000]
    # No advance past the last gate_px before the bifurcation until the J tip points to the
    # chosen side: the tip needs 5-6 px to stop from the push cap (0.9 mm at the acceleration
    # cap, one frame late), and the roadmap's junction lies up to a vessel radius (10-13 px)
    # past the carina, where the branch is taken; 24 px stops the tip before the carina.
    gate_px: 24.0        # px, [0-1000]
    # The J tip's sideways offset follows cos(rotation) around a middle that bends shift (the
    # wire lies on the outer wall), so the side is judged against the range of offsets seen
    # while the tip was turned by at least sweep_deg (160 deg: about a second at the search
    # speed): "on the side" = at least side_fraction of the half range towards it (0.85: within
    # ~30 deg, well clear of the |cos| < 0.3 where a J tip goes straight on into the carina). A
    # range under gate_offset_px is noise, not a J tip.
    gate_offset_px: 1.5  # px, [0-100]
    side_fraction: 0.85  # 1, [0.05-0.95]
    sweep_deg: 160.0     # deg, [0-720]
    # Turning speed of the sweep, a constant turn (the offset's gradient vanishes where the tip
    # points squarely to one side, so a gradient step cannot find the side): the rotation cap,
    # 5 deg per frame at 30 fps, since the tip stands still meanwhile. Also the turn while a
    # stall recovery pulls back.
    search_deg_s: 150.0  # deg/s, [0.1-1000], <= limits.max_rotation_deg_s
    # The wire's twist: the J tip points the same way every 360 deg, but the twist adds up in
    # the introducer (the supervisor stops the robot at +-1080 deg). Beyond free_twist_deg
    # either way a sweep turns towards zero, and away from the bifurcations (not on the final
    # approach) the rotation is unwound by whole turns to within +-180 deg; a sweep reaching
    # max_twist_deg turns back. 180 deg: half a turn either way gives a sweep every direction;
    # 540 deg: a sweep's full turn beyond that, still half the travel limit away.
    free_twist_deg: 180.0  # deg, [180-720]
    max_twist_deg: 540.0   # deg, [360-1000], >= free_twist_deg + 180, < the travel limit 1080
    # Entering the chosen branch (the J tip pointed to it at the gate, up to pass_px past the
    # junction, the tip on the route) the push is at least entry_push_mm_s. The law's push is
    # the error's share along the push column, and where the route turns sharply (branches at
    # up to 90 deg, or curving back) the desired point lies round the corner, to the side of
    # the tip's motion down the parent vessel: that share falls to zero, or below, before the
    # tip reaches the branch's ostium (the roadmap's junction lies up to two parent radii
    # before it), and the tip stands there until the stall watch pulls it back. 3 mm/s, half
    # the push cap, carries it the 2-4 mm on within the stall watch's 1.5 s; a J tip that meets
    # the carina instead raises the force and is pulled back as before (ablation of 0, 1.5,
    # 3 and 6 mm/s in docs/servo.md). 0 turns it off.
    entry_push_mm_s: 3.0   # mm/s, [0-100], <= limits.max_push_mm_s

  # The final approach: past every bifurcation and within distance_px of the target, the J tip
  # is turned (reversing when the offset grows) until the tip sits within lateral_tolerance_px
  # of the centreline the target lies on; the bent tip otherwise sits beside it. 150 px (~25 mm)
  # out at the rotation cap centres it while it still advances at full speed, so that it does
  # not wait at the target for its J tip.
  final_approach:
    distance_px: 150.0         # px along the route, [0-1000]
    lateral_tolerance_px: 1.0  # px, [0.01-100]; the offset jitters by about a pixel
    # Below the cap, as the tip still advances meanwhile and the offset is judged on each frame
    # (4 deg a frame at 30 fps).
    search_deg_s: 120.0        # deg/s, [0.1-1000], <= limits.max_rotation_deg_s
    # An offset that never gets within the tolerance (the wire's body on the outer wall of a
    # curve) would have the J tip turned on and on: the turn reverses, towards zero, at this
    # rotation either way. 900 deg: the supervisor's travel limit of 1080 deg less half a
    # turn of margin, beyond the 540-720 deg a final approach after a sweep reaches.
    max_twist_deg: 900.0       # deg, [180-1000]
    # Arrived as close as the vessel allows: the tip at the target's place along the route
    # (within the target tolerance), the J tip held at the smallest sideways offset its turning
    # reaches (turned past it and back), and the tip at most beside_max_px from the target. In
    # a curved vessel end the pushed wire's body lies on the outer wall, 4-6 px (about 1 mm)
    # off the centreline the target lies on, and the J tip's bend brings it no closer; the tip
    # is then at the target's cross-section of the vessel, which is what the operator asked
    # for. 8 px stays within the lumen of the 2-4 mm vessels at 0.16-0.3 mm/px. On a route
    # planned on the roadmap the limit is the larger of this and the lumen's radius at the
    # target as the roadmap measures it (a 4 mm trunk at 0.15 mm/px is 13 px in radius, where
    # the wire lies 9-13 px off the centreline); 0 with a route that has no lumen radius turns
    # the rule off (arrival only within the target tolerance).
    beside_max_px: 8.0         # px, [0-100]

  # Stall: servoing this long (a sweep at a bifurcation's gate, the final approach's turning of
  # the J tip and pauses do not count) without the tip gaining min_progress_px along the route
  # or towards the target (advancing, it gains 20-40 px/s; the tracked tip jitters by about a
  # pixel; near the target, half the rest counts). At a carina the J tip stands against the
  # wall, Broyden learns that pushing does nothing and the push stays near zero.
  stall:
    time_ms: 1500           # ms, [100-60000]
    min_progress_px: 4.0    # px, [0.1-100]
    # Recovery pulls the tip back to pullback_px behind the bifurcation's gate (or behind where
    # it stood), forgets the side chosen there and sweeps again; at 5 mm/s, away from the walls
    # and below the push cap. A tip in a branch the route does not take is pulled back alike,
    # to pullback_px behind that bifurcation's gate, with the same speed and longest pull.
    pullback_px: 20.0       # px, [1-1000]
    pullback_mm_s: 5.0      # mm/s, [0.01-100], <= limits.max_push_mm_s
    # A pull this long that does not bring the tip back fails the route: 180 px at 6 px/mm,
    # 90 px at 3 px/mm (the paper's phantom at 512 px), more than the way back from the carina
    # or from a stall up to 30 px past the junction (the gate and pullback_px behind it: 75 px)
    # plus the slack pushed in while stalled; 20 mm (60 px at 3 px/mm) fell short at 512 px.
    max_pullback_mm: 30.0   # mm, [0.1-1000]
    # While pulling back, the J tip is turned by this much (always the same way, so that stall
    # after stall it meets the wall that stopped it at a new angle).
    turn_deg: 90.0          # deg, [0-360]
    # More stalls than this on one route fail it (zero velocity, the note says why).
    max_retries: 3          # count, [0-100]
    # Pressed into a wall: the proximal force risen by this much over the force while the tip
    # last advanced (its sliding friction), with the tip not advancing since, is a stall at
    # once. A wire buckling behind a stopped tip adds ~0.25 N per mm pushed; a free advance's
    # friction grows by ~0.005 N per mm and the load cell jitters by ~0.005 N, so 0.3 N is
    # about a millimetre of buckling and far above what an advancing tip shows.
    force_rise_n: 0.3       # N, [0.01-50]
    # Standing still excused (a sweep at a gate, the final approach's turning of the J tip)
    # ends: this much servoing without the tip gaining min_progress_px and the stall watch
    # judges it again, so a J tip that never finds its side (close junctions whose gates take
    # turns, a branch that gives it none) ends in a recovery or a failure, never in a robot
    # standing in auto. The longest sweep turns from one twist limit to the other (1080 deg at
    # 150 deg/s, 7 s) and the final approach's from 900 deg to -900 (15 s at 120 deg/s); 20 s
    # is beyond both. Within twice the target tolerance the final approach stays excused.
    excused_max_ms: 20000   # ms, [1000-600000], > time_ms
    # Held by the route's friction: a stall (by the time) during which the force cap left at
    # most this fraction of the push (0 = the stop, 1 = the full push), both while the tip last
    # advanced and all the wait since, with the force not risen by force_rise_n, ends the route
    # at once with the force and the distance left named. The force there is the wire's
    # friction along its whole path (it grows with the inserted length and the path's turning)
    # at the stop level, not a press at the tip: pulling back and advancing again meets the
    # same friction at the same place, and only a push above force_stop_n would go on. 0.25 is
    # the force within a quarter of the cap's span (0.09 N) of force_stop_n: a J tip caught at a
    # carina from a freer advance (its friction lower) stalls, is pulled back and turned as
    # before; a tip still creeping forward under the cap gains ground and is never stalled.
    held_push_share: 0.25   # fraction, [0-0.95]
    # Slipped over the stop: a force this far over limits.force_stop_n is a stall at once (held
    # as above if the tip advanced at the stop before, else pressed: pulled back). The cap holds
    # the push at the stop, but where the wire's friction is above it each slip forward reads
    # more than the stop, and the next may reach the supervisor's hard limit (1.5 N): 0.05 N is
    # a third of the 0.15 N between the stop and the hard limit, three times the load cell's
    # 3-sigma noise (0.015 N) over the stop.
    slip_over_stop_n: 0.05  # N, [0.01-50], force_stop_n + this < supervisor.force_hard_limit_n

# Route planning on the roadmap (libs/roadmap, docs/roadmap.md): the route from the tracked tip
# to the operator's target along the vessel centrelines, planned at each new target on the
# latest roadmap. Sizes in px of the reference pixel spacing below (the paper's phantom at
# 1024 px: vessels 20-26 px wide); a roadmap of another spacing scales them.
roadmap:
  # Which way the vessels differ from the background: dark (X-ray contrast, dyed phantom
  # lumens) or bright.
  vessel_polarity: dark
  # Vesselness computed at 1/downsample size (integer, 1..8): 2 keeps a 10 px vessel 5 px wide
  # and costs a quarter of full size.
  downsample: 2
  # Hessian scales, Gaussian sigma in px (each 0.5..50): about a third of the vessel widths,
  # from a wire-sized 0.9 mm vessel to the 4.4 mm trunk (Frangi's multi-scale rule).
  scales_px: [3.0, 4.5, 6.0, 8.0, 10.0]
  # Where the image has vessels wider than those scales cover (a 6-8 mm aortic trunk, whose
  # walls alone they see), wider scales (x1.4 steps, at most 4) find them there; an image
  # without such vessels is analysed with the scales above alone (true or false).
  wider_scales: true
  # Frangi's blob suppression beta (0.05..5) and structure term c as a fraction of the
  # strongest Hessian (0.01..5): the usual 0.5 for both.
  frangi_beta: 0.5
  frangi_c_fraction: 0.5
  # Vessel where the vesselness reaches this share of its 99.5th percentile (0.01..0.99): low
  # enough to keep thin branches, high enough to leave the background's shading out.
  threshold_fraction: 0.15
  # Vessel parts smaller than this are noise, px^2 (0..1e7): about a 20 px long piece of a thin
  # vessel.
  min_part_area_px: 400.0
  # Holes up to this area are filled, px^2 (0..1e7; a disc of 30 px radius): the vesselness is
  # low in the blob-like middle of a junction or an aneurysm, and a hole would make a loop.
  max_hole_area_px: 3000.0
  # A skeleton end branch reaching less than this beyond its junction's lumen radius is a spur
  # (a wide junction's bump, an aneurysm dome, a clip on the wall), not a vessel, px (0..1000;
  # 60 px = 10 mm: a branch end that holds a target is longer).
  spur_max_px: 60.0
  # A click farther than this from every centreline and outside the vessels is not a vessel
  # target, px (0.5..1000): about two lumen radii, so a click on the wall still counts.
  snap_max_px: 25.0
  # The tracked tip may lie on the outer wall of a bend; farther than this from a centreline it
  # is not in a vessel, px (0.5..1000).
  tip_snap_max_px: 40.0
  # Route points every step_px (0.25..20; the servo looks 40 px ahead), the path smoothed with a
  # Gaussian of smoothing_px (0..50) so the lookahead point does not jitter.
  step_px: 2.0
  smoothing_px: 4.0
  # A branch's side is judged this far into it, px (2.5..1000; ~7 mm), beyond the junction's
  # widening.
  side_probe_px: 40.0
  # The pixel spacing the px sizes above (and in roadmap_motion) are for, mm in the vessels'
  # plane (0.001..10): the paper's phantom at 1024 px.
  reference_pixel_spacing_mm: 0.166

# Motion of the anatomy (breathing) between the roadmap and each live frame, estimated on the
# background with the vessels masked out (Gauss-Newton registration, shift + scale); the route
# and target move with it (docs/roadmap.md).
roadmap_motion:
  # false: the route stays where the roadmap put it (for a fixed phantom).
  enabled: true
  # Compared at 1/downsample size (integer, 1..16; 8 gives 128x128 of 1024): the background's
  # shading, the clip and the lead wire are coarse, and a coarse image converges from the last
  # frame's estimate.
  downsample: 8
  # Gaussian smoothing of the compared images, px of the compared size (0..20).
  smoothing_px: 1.0
  # Vessels grown by this before masking them out, px (0..200; 24 px = 4 mm): breathing moves
  # them up to 2 mm, and where the roadmap's contrast and the live wire lie the images differ.
  mask_dilate_px: 24.0
  # Gauss-Newton steps per estimate (1..1000; warm-started from the last one), and the step
  # below which it has converged, in compared px (1e-8..0.5; 0.01 = 0.08 px of the frame).
  max_iterations: 20
  epsilon: 0.01
  # A shift beyond max_shift_px (1..10000; 80 px = 13 mm) or a scale change beyond
  # max_scale_change (0.001..0.45) is not breathing: the last estimate is kept.
  max_shift_px: 80.0
  max_scale_change: 0.05
  # Estimate on every n-th live frame (1..1000): breathing moves the anatomy up to 3 px per
  # frame at 30 fps, so every frame.
  every_frames: 1

# The servo app's control loop (apps/endoservo-servo, libs/control; docs/architecture.md).
servo_app:
  # Control period, ms (0.5..100): 200 Hz, so the supervisor's stops take effect within 5 ms,
  # well inside one 33 ms frame, and the drives' RPDOs stay far below what a 1 Mbit/s CAN
  # carries.
  control_period_ms: 5.0
  # Arrival tolerance of a target sent without one, px (0.1..100): the task asks for 3 px; 2
  # keeps a margin. Or, instead of this key, target_tolerance_mm (0.01..20 mm), converted with
  # the roadmap's pixel spacing; both keys, or a mm value before a roadmap, is an error.
  target_tolerance_px: 2.0
  # Force feedback to the master's MR brake, levels 0..1: its off-state drag (min, at most max),
  # the cap for this session (max), and the force rendered at the cap, N (0.01..50): above the
  # supervisor's 1.5 N hard limit, so the resistance still grows while the stop comes near.
  feedback_min_level: 0.05
  feedback_max_level: 0.8
  feedback_force_at_max_n: 2.0
  # servo_status every n control periods (1..10000; 10 = 20 Hz, enough for a display), and on
  # every transition.
  status_every_periods: 10
  # The master link's loss window, ms (10..60000): master commands lost on the link (gaps in
  # their sequence) count this long. A master that goes stale with losses in the window is the
  # link's doing and holds with LINK_LATENCY, not MASTER_STALE; 1 s holds about 100 commands
  # at the console's rate, so an occasional loss of 1 % still shows.
  link_loss_window_ms: 1000
  # Haptic guidance in teleop (a virtual fixture, docs/servo.md): beside the force, the brake
  # resists while the operator's command takes the tip away from the planned route: pushing
  # with the J tip not on the chosen branch's side near a bifurcation, pushing with it towards
  # an aneurysm's neck found on the roadmap, turning it towards the side to avoid there, or
  # pushing on off the route. Never while pulling back. The brake renders the larger of the
  # force's and the guidance's level, clamped to feedback_min_level..feedback_max_level.
  guidance:
    # On or off (true/false). Off by default: an assistance the operator asks for.
    enabled: false
    # Level at full resistance, 0..1 (the session cap feedback_max_level still applies): 0.8,
    # the cap, a hand feels it at once (the brake's off-state drag is 0.05).
    max_level: 0.8
    # A hazard (bifurcation or neck) is looked at from approach_px before it along the route to
    # pass_px past it, px of the roadmap (0.166 mm/px); the level grows to full over the first
    # ramp_px. 120 px (20 mm) is 10 s at the teleop push of 1 mm/s and 2.5 s at the supervisor's
    # cap of 8 mm/s (with 5 Hz frames, 2.5 s gives the hand time to feel and stop before the
    # bifurcation's gate); 30 px ramps it within a few frames. approach_px 1..2000, ramp_px
    # 1..approach_px, pass_px 0..1000.
    approach_px: 120.0
    ramp_px: 30.0
    pass_px: 20.0
    # Where the tip sits across the route tells the J tip's side: it bends the tip's image ~10
    # px to the side it points to, while the wire's body wanders a few px about the route (the
    # route bends towards the chosen branch near a junction). Near a bifurcation the tip may sit
    # up to -branch_side_px towards the other branch unresisted (-50..50 px; -5: beyond the
    # body's wander of 3-4 px, short of a J tip turned away); near a neck it may sit up to
    # neck_clear_px towards it (-50..50 px); the resistance is full side_ramp_px beyond these
    # (0.1..100 px).
    branch_side_px: -5.0
    neck_clear_px: 5.0
    side_ramp_px: 3.0
    # Farther from the route than this the tip is off it (a wrong branch or a dome): pushing on
    # is resisted fully. px, 1..500: beyond the widest lumen's radius (4 mm, 24 px) plus the J
    # tip's bend (10 px), so that a tip against the wall of a wide vessel is still on the route.
    off_route_px: 40.0
    # The master's command counts as a push (resisted) or a pull (never resisted) beyond
    # push_deadband_mm_s (0..10 mm/s), as a rotation beyond rotation_deadband_deg_s (0..100
    # deg/s): a hand at rest jitters below these.
    push_deadband_mm_s: 0.2
    rotation_deadband_deg_s: 2.0
    # Turning away: while the operator turns near a hazard without pushing or pulling, the
    # tip's offset moved more than turn_shift_px towards the side to avoid since the turn began
    # (0.1..100 px: 3, beyond the tracked tip's jitter of 0.5-1 px, a quarter of what a J tip
    # turned from one side to the other moves it) gives rotation_level (0..1).
    turn_shift_px: 3.0
    rotation_level: 0.6
    # The tip's place along the route is searched within window_px of the last one (1..5000 px),
    # so that a route folding back near itself does not make it jump.
    window_px: 90.0
    # Aneurysm necks on the roadmap: along the route, the vessel mask reaching ratio times
    # (1.01..20) and min_excess_px (0..500 px) farther to one side than to the other, searched
    # out to max_reach_px (1..1000 px), away from the graph's junctions by junction_clear_px
    # (0..1000 px, beyond the junction's radius), over at least min_run_px of the route
    # (0..1000 px). A vessel 20-30 px wide reaches 10-15 px each side; a dome of 6-8 mm 35-50 px.
    neck:
      ratio: 1.8
      min_excess_px: 10.0
      max_reach_px: 80.0
      junction_clear_px: 20.0
      min_run_px: 6.0

# The servo app's live view (endoservo-servo --display).
live_view:
  # Known length the operator clicks to calibrate the image scale ('c', then its two ends), mm
  # (0..500; 0 offers no calibration): for a camera whose frames carry no pixel spacing. 10 mm
  # is a common ruler mark on a bench phantom; set it to what the image shows.
  calibration_length_mm: 10.0
