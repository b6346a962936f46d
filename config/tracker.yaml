# Scale-adaptive mean-shift tip tracker (libs/tracking). Every key is required; an unknown key
# is an error (typo detection). Override on a command line with --set tracker.KEY=VALUE.
tracker:
  # ---- the paper's parameters (Jin, Song, Wang, section III.C) ----
  epsilon: 0.1            # px^2: iterations stop when the squared shift is at most this
  max_iter: 15            # mean-shift iterations per frame at most (bounds the time per frame)
  theta_s: 0.05           # |log h| above this means the scale changed: run the backward check
  theta_c: 0.1            # |log(h * h_back)| above this: forward and backward scales disagree
  c1: 0.1                 # pull to the initial scale when they disagree: alpha = c1 s_default / s
  beta: 0.1               # weight of the new scale when the check failed
  gamma: 0.3              # weight of the new scale when it passed or the scale did not change
  bins_per_channel: 16    # histogram bins per channel (grey: 16 bins, colour: 16^3)
  kernel: epanechnikov    # kernel profile: epanechnikov (the paper's), uniform or biweight
  scale_update: moment    # paper (Eq. 21 with Eq. 19's distance term) or moment (see README)
  force_grey: false       # track colour frames on their luminance (computed in the region only)

  # ---- status thresholds on the Bhattacharyya similarity of the target ellipse ----
  low_confidence_similarity: 0.5  # below: low confidence, the servo must not act on it
  lost_similarity: 0.3            # below: lost (the search region holds no target-like pixels)
  min_visible_fraction: 0.5       # less of the box inside the image: the target left, lost

  # ---- robustness additions (not in the paper; set to the neutral value to get the paper) ----
  # (score = similarity + template_weight * template NCC; with the template off it is the
  #  similarity; its reference is a running mean over confidently tracked frames)
  background_weighting: true      # Vojir's background-ratio weights (target like background)
  background_share: 0.7           # share of those weights in grey; the rest is the paper's Eq. 14 (ablation in README)
  background_share_colour: 1.0    # the same for colour frames tracked in colour (16^3 bins tell target from background)
  background_margin: 0.5          # background ring = box grown by this share of its size per side
  background_update_rate: 0.05    # background histogram update per confident frame (0 = fixed)
  kernel_scale: 1.3               # kernel semi-axes relative to the target's (1 = the paper)
  min_kernel_semi_axis_px: 3.0    # px: a 4 px wire still gets a kernel wider than its motion
  min_scale: 0.1                  # scale relative to the initial box, lower bound
  max_scale: 10.0                 # upper bound (a target 10x its first size is a new target)
  max_scale_step: 1.1             # one frame's scale change h within [1/this, this] (no runaway)
  min_box_side_px: 2.0            # px: boxes never get thinner than this
  motion_prediction: false        # also start at the constant-velocity prediction (changes no world: off)
  multi_start: false              # restart around the position when the similarity drops (changes no world: off)
  multi_start_radius: 1.0         # restart points at this many box sizes from the position
  restart_ratio: 0.85             # restart below this share of the running reference score
  template_weight: 0.0            # rank candidate modes by similarity + this * template NCC
  template_refine: false          # move the final box to the nearby template NCC maximum
  template_update_rate: 0.05      # template update per confident frame (0 = keep init's)
  marker_centring: true           # init box holds a dark/bright blob (tip marker): centre on it
  tip_search: true                # box on the open end of a line (wire tip): walk to the end
  tip_search_length: 1.0          # box lengths the walk goes beyond the box (and max jump)
  reacquire: true                 # after a loss, search around the last position each frame
  reacquire_radius: 4.0           # box sizes: the search radius grows up to this
  reacquire_ratio: 0.9            # share of the reference score needed to re-acquire
