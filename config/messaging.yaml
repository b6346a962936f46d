# LCM messaging (libs/messaging, apps endoservo-camera / -trackd / -replay-check). Every key is
# required; an unknown key is an error. Override with --set messaging.KEY=VALUE.
messaging:
  # LCM provider URL. Empty = as LCM users expect: the LCM_DEFAULT_URL environment variable if
  # set, else LCM's default udpm://239.255.76.67:7667?ttl=0 (ttl=0 keeps the traffic on this
  # host). For 1024x1024 frames at 60 fps add &recv_buf_size=4194304 (the net.core.rmem_max of
  # these machines; the kernel doubles it to 8 MiB = 8 frames): a frame is 16 UDP fragments of
  # 64 KiB, and the default 208 KiB buffer cannot hold even one while the receiver is
  # descheduled. On a loaded machine, run publisher and subscriber SCHED_FIFO as well
  # (docs/results/transport.md has the drops and latencies measured).
  lcm_url: ""
  # One channel per message type (keys are the lcm_types/ type names without _t). Plain names
  # only: LCM treats a subscription's channel as a regular expression.
  channels:
    frame: FRAME
    master_command: MASTER_COMMAND
    force_reading: FORCE_READING
    tip_track: TIP_TRACK
    target: TARGET
    tracker_init: TRACKER_INIT
    axis_command: AXIS_COMMAND
    axis_state: AXIS_STATE
    servo_status: SERVO_STATUS
    force_feedback: FORCE_FEEDBACK
    tip_truth: TIP_TRUTH
    roadmap: ROADMAP

# endoservo-camera: frames from an image folder, a video file or a V4L2 camera.
camera:
  # Publishing rate, frames per second (paced in real time against the monotonic clock).
  # 30 fps is a typical fluoroscopy rate and what the paper's camera gives.
  # Range 0.1..1000.
  rate_fps: 30.0
  # raw (uncompressed, what the tracker reads without a decode) or jpeg (about 10x smaller on
  # camera images: for recording long sessions or a slow link).
  encoding: raw
  # JPEG quality 1..100 when encoding = jpeg; 90 keeps the wire's edges for the tracker.
  jpeg_quality: 90
  # grey (the tracker's usual input, like fluoroscopy) or colour (BGR).
  colour: grey
  # After the last image of a folder or video: start again (true) or stop (false).
  loop: false
  # Size of a pixel in the image plane, mm per px, carried by every frame (frame_t.
  # pixel_spacing_mm): from a calibration of this camera (a known length in the image). 0 is
  # unknown: distances stay in px. A DICOM run (--dicom) brings its own spacing from its tags;
  # a value > 0 here overrides it. Range 0..100.
  pixel_spacing_mm: 0.0

# endoservo-trackd: the tracker as a service (tracker parameters: config/tracker.yaml).
trackd:
  # Frames kept so that a tracker_init message can name the frame the box was drawn on,
  # count: at 30 fps, 60 frames = 2 s of operator reaction time.
  # Range 1..1000.
  init_frame_history: 60
  # The box of a tracker_init message may not exceed this share of the frame's area: a box
  # bigger than that is a mis-drag, not a wire tip.
  max_init_box_area_fraction: 0.25
