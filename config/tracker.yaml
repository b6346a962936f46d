# Scale-adaptive mean-shift tip tracker (libs/tracking). Every key is required; an unknown key
# is an error (typo detection). Override on a command line with --set tracker.KEY=VALUE.
# Each line: the value, its unit and range [min, max], and why.
tracker:
  # ---- the paper's parameters (Jin, Song, Wang, section III.C) ----
  epsilon: 0.1            # px^2, (0, 100]: iterations stop at a squared shift this small (sub-pixel)
  max_iter: 15            # iterations, [1, 100]: mean-shift steps per frame at most (bounds the time per frame)
  theta_s: 0.05           # [0, 1]: |log h| above this means the scale changed: run the backward check
  theta_c: 0.1            # [0, 1]: |log(h * h_back)| above this, forward and backward scales disagree
  c1: 0.1                 # [0, 1]: pull to the initial scale when they disagree, alpha = c1 s_default / s
  beta: 0.1               # [0, 1]: weight of the new scale when the check failed (a doubtful scale moves little)
  gamma: 0.3              # [0, 1]: weight of the new scale when it passed or the scale did not change
  bins_per_channel: 16    # bins, [2, 32]: histogram bins per channel (grey: 16, colour: 16^3); fewer blur the target into its background
  kernel: epanechnikov    # epanechnikov (the paper's), uniform or biweight: the kernel profile of the histograms and the step
  scale_update: moment    # moment or paper: moment sees a target larger than its ellipse when kernel_scale > 1; paper is Eq. 21
  force_grey: false       # true or false: track colour frames on their luminance (computed in the search region only)

  # ---- status thresholds on the Bhattacharyya similarity of the target ellipse ----
  low_confidence_similarity: 0.5  # [lost_similarity, 1]: below, low confidence: the servo must not act on it
  lost_similarity: 0.3            # [0, 1]: below, lost: the search region holds no target-like pixels
  min_visible_fraction: 0.5       # share of the box, [0, 1]: less of the box inside the image means the target left: lost

  # ---- robustness additions (not in the paper; the neutral value gives the paper's method) ----
  background_weighting: true      # true or false: Vojir's background-ratio weights, so grey levels of the surroundings get no weight
  background_share: 0.7           # [0, 1]: share of those weights in grey frames, the rest the paper's Eq. 14 (a grey histogram alone tells target from background less well)
  background_share_colour: 1.0    # [0, 1]: the same for colour frames tracked in colour (16^3 bins tell target from background)
  background_margin: 0.5          # box sizes per side, [0.05, 4]: the background ring is the box grown by this
  background_update_rate: 0.05    # per confident frame, [0, 1]: background follows slow lighting changes (0 keeps init's)
  kernel_scale: 1.3               # [1, 3]: kernel semi-axes over the target's, so the step sees a target that moved or grew (1 = the paper)
  min_kernel_semi_axis_px: 3.0    # px, [0.5, 50]: a 4 px wire still gets a kernel wider than its motion per frame
  min_scale: 0.1                  # scale of the init box, [0.01, 1]: lower bound (smaller is no longer the target)
  max_scale: 10.0                 # scale of the init box, [1, 100]: upper bound (a target 10x its first size is a new target)
  max_scale_step: 1.1             # per frame, [1, 2]: one frame's scale change h within [1/this, this], so a biased estimate cannot run away
  min_box_side_px: 2.0            # px, [1, 100]: boxes never get thinner than this
  # The template: a coarse grey picture of the target, ranking the modes of the search after a
  # loss by similarity + template_weight * its cross-correlation (a histogram ignores where the
  # grey levels are, so a clip with the tip's levels scores like the tip).
  template_weight: 0.0            # [0, 10]: weight of the template's correlation (0: the histogram alone, no template kept)
  template_refine: false          # true or false: move the final box to the nearby template correlation maximum (needs template_weight > 0)
  template_update_rate: 0.05      # per confident frame, [0, 1]: template follows the target's look (0 keeps init's)
  marker_centring: true           # true or false: an init box holding a dark/bright blob (tip marker) is centred on that blob each frame
  tip_search: true                # true or false: an init box on the free end of a wire is kept on that end by a walk along the wire
  tip_search_length: 1.0          # box lengths, [0.1, 10]: how far beyond the box the walk goes, and its longest jump a frame (a fast push)
  reacquire: true                 # true or false: after a loss, search the whole image over successive frames, nearest the last trusted position first
  reacquire_radius: 4.0           # box sizes, [0.1, 20]: the wide search of a doubtful marker fix (a jump between frames) reaches this far
  reacquire_ratio: 0.9            # share of the reference score, [0, 1]: a found mode must score this much (the reference is the running mean on confident frames)
  reacquire_starts_per_frame: 4   # [1, 100]: starts of the search after a loss a frame (one box-size cell each, a few box areas of pixels), the rest carried to the next frames; bounds its cost whatever the image size
