#pragma once
// Scale-adaptive mean-shift (ASMS) tip tracker: section III of Jin, Song and Wang, "Guidewire
// Tracking based on Visual Algorithm for Endovascular Interventional Robotic System", which is
// the method of Vojir, Noskova and Matas, "Robust scale-adaptive mean-shift for tracking"
// (Pattern Recognition Letters 2014).
//
// Per frame: a kernel-weighted histogram of the candidate ellipse (Eq. 10-11), weights per pixel
// (Eq. 14, optionally with Vojir's background ratio), a joint position and scale step (Eq. 16-21)
// iterated until the shift is under epsilon or max_iter, then the forward-backward scale check
// and scale blending of section III.C. What the init box holds chooses, once, how the target
// is located each frame from that mode: a radio-opaque tip marker is centred on (marker
// centring), the free end of a wire without one is walked to along the wire (tip search), and
// anything else is the histogram's mode alone; each has its own status policy. Robustness
// additions (all in TrackerParams, each can be switched off to get the paper's plain method):
// background-ratio weights, a kernel larger than the target, a second-moment scale step, the
// two tip locators, an optional coarse grey template, and re-acquisition after a loss. Only
// pixels around the target are read: the work per frame is proportional to the search region,
// never to the image.
//
// Usage:
//   AsmsTracker tracker(TrackerParams::fromConfig(doc.section("tracker")));
//   tracker.init(viewOf(first_frame), Box::fromCorner(x, y, w, h));
//   for (...) { TrackResult r = tracker.update(viewOf(frame)); ... }
#include <memory>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking {

/// Profile k(r) of the radially symmetric kernel, r = normalised squared distance (<1 inside).
enum class KernelProfile : uint8_t {
  kEpanechnikov,  ///< k = 1 - r, g = -k' = 1: the paper's (and Vojir's) choice
  kUniform,       ///< k = 1; the step uses a flat g = 1 (Comaniciu's flat kernel)
  kBiweight,      ///< k = (1 - r)^2, g = 2 (1 - r): smoother, centre-weighted
};
const char* toString(KernelProfile k);
/// "epanechnikov", "uniform", "biweight"; throws InvalidInput otherwise.
KernelProfile kernelProfileFromString(const std::string& name);

/// How the scale of the candidate is updated in each mean-shift iteration.
enum class ScaleUpdate : uint8_t {
  /// The paper's Eq. 21 with the distance term of its gradient Eq. 19 (as in Vojir's paper):
  /// h1 = h0 (1 - sum w k / G + sum w g r / G). Valid with kernel_scale = 1.
  kPaper,
  /// Second-moment form h1 = h0 sqrt(2 sum w r_t / sum w), r_t the normalised squared distance
  /// to the target ellipse at h0, summed over the kernel: exact in one step for a uniformly
  /// weighted elliptic target inside the kernel, and it sees a target larger than the target
  /// ellipse when kernel_scale > 1 (the paper's form cannot grow past its kernel).
  kMoment,
};
const char* toString(ScaleUpdate s);
ScaleUpdate scaleUpdateFromString(const std::string& name);

struct TrackerParams {
  // ---- the paper's parameters (section III.C, values from its text) ----
  double epsilon = 0.1;    ///< stop when the squared shift ||y_t - y_{t-1}||^2 <= epsilon (px^2)
  int max_iter = 15;       ///< mean-shift iterations per frame at most
  double theta_s = 0.05;   ///< |log h| above this: the scale changed, run the backward check
  double theta_c = 0.1;    ///< |log(h h_back)| above this: forward and backward disagree
  double c1 = 0.1;         ///< pull towards the initial scale: alpha = c1 s_default / s_{t-1}
  double beta = 0.1;       ///< weight of the new scale when the check failed
  double gamma = 0.3;      ///< weight of the new scale when it passed (or did not change)
  int bins_per_channel = 16;  ///< histogram: m = bins (grey) or bins^3 (colour)
  KernelProfile kernel = KernelProfile::kEpanechnikov;
  ScaleUpdate scale_update = ScaleUpdate::kMoment;

  /// Track colour frames on their luminance (computed only inside the search region).
  bool force_grey = false;

  // ---- status thresholds on the Bhattacharyya similarity of the target ellipse ----
  /// Below this the result is kLowConfidence (do not servo on it). Also returned when the
  /// forward-backward scale check failed.
  double low_confidence_similarity = 0.5;
  /// Below this (or when the background explains the candidate better than the target model,
  /// or less than min_visible_fraction of the box is inside the image) the target is kLost.
  double lost_similarity = 0.3;
  /// Share of the box area that must lie inside the image; less means the target left.
  double min_visible_fraction = 0.5;

  // ---- robustness settings (not in the paper; each one documented in config/tracker.yaml) ----
  /// Vojir's background-ratio weights: w = max(0, sqrt(q/p)/rho_q - sqrt(b/p)/rho_b), where b
  /// is a histogram of a ring around the target, so background-like grey levels get no weight.
  bool background_weighting = true;
  /// Share of the background-ratio weights in the weights actually used; the rest is the
  /// paper's Eq. 14, for grey frames (or colour ones tracked on their luminance). Measured on
  /// every world: 0.7 in grey (the car, the ball and the pedestrian gain, nothing loses), 1 in
  /// colour (see the README's ablation).
  double background_share = 0.7;
  /// The same for colour frames tracked in colour (16^3 bins): measured best at 1 there.
  double background_share_colour = 1.0;
  /// Ring of the background histogram: the box grown by this share of its size on each side.
  double background_margin = 0.5;
  /// Exponential update rate of the background histogram while tracking confidently
  /// (0 = keep the one from init, as the paper).
  double background_update_rate = 0.05;
  /// Kernel ellipse semi-axes = kernel_scale * h * (target semi-axes); > 1 lets the step see
  /// beyond the target (fast motion, growth). 1 = the paper.
  double kernel_scale = 1.3;
  /// Kernel semi-axes never shorter than this (px), so a 4 px wide wire still gets a search
  /// window wider than its own motion per frame.
  double min_kernel_semi_axis_px = 3.0;
  /// Scale relative to the initial box is kept within [min_scale, max_scale].
  double min_scale = 0.1;
  double max_scale = 10.0;
  /// The scale change h of one frame (before the blending of III.C) is kept within
  /// [1/max_scale_step, max_scale_step]: with a biased scale estimate (background pixels that
  /// look like the target) forward and backward runs agree on a wrong growth, and this bound
  /// with the paper's blending keeps the box from running away.
  double max_scale_step = 1.1;
  /// Box sides never shorter than this (px).
  double min_box_side_px = 2.0;
  /// Weight of the coarse grey template's normalised cross-correlation (asms_core.hpp) in the
  /// score that ranks the modes of the search after a loss, and in the reference score that
  /// search must reach: score = similarity + template_weight * correlation (a running mean of
  /// it on confidently tracked frames is the reference). 0 ranks by the histogram alone.
  double template_weight = 0.0;
  /// Move the final mode to the nearby maximum of the template correlation (hill-climb in
  /// steps of a template cell down to 1 px).
  bool template_refine = false;
  /// Exponential update rate of the template on confidently tracked frames (0 = keep init's).
  double template_update_rate = 0.05;
  /// Marker centring: when the init box holds a compact blob darker (or brighter) than
  /// anything in the ring around it (a radio-opaque tip marker), centre on that blob each frame
  /// instead of trusting the histogram mode (which, for a box much larger than the marker, is
  /// pulled along the shaft and the vessel walls), search for it around the last position when
  /// it is not where the motion puts it (a fast push), and take the status from how
  /// marker-like the blob is. Decides from the init box: targets without such a blob (natural
  /// scenes, a tip without a marker) are not affected.
  bool marker_centring = true;
  /// Tip search (for a wire tip): when the init box holds the end of a line-like structure
  /// that leaves the box on the other side, walk along the line each frame to its end and keep
  /// the box at the init offset from it (a histogram cannot tell the tip from the shaft).
  /// Targets that are not open lines (a ball, a car, a pedestrian) are not affected.
  bool tip_search = true;
  /// How far beyond the box the walk goes, in box lengths; also the longest jump the walk may
  /// make the box do in one frame.
  double tip_search_length = 1.0;
  /// After a loss, search the whole image, nearest the last trusted position first, over
  /// successive frames: each frame a start at the last position and reacquire_starts_per_frame
  /// - 1 more of a grid of one box size (mean-shift starts; for a marker, windows of the marker
  /// search), carried on from frame to frame, so a frame reads a few box areas of pixels
  /// whatever the image size. kTracking again when the best mode's score is at least
  /// reacquire_ratio times the reference score (see template_weight), its similarity at least
  /// low_confidence_similarity, and the model explains it better than the background (for a
  /// marker: a blob of a jump's strength); every frame before is kLost.
  bool reacquire = true;
  /// The wide search of a doubtful marker fix (a jump between frames), box sizes.
  double reacquire_radius = 4.0;
  double reacquire_ratio = 0.9;
  int reacquire_starts_per_frame = 4;

  /// Reads every key of the `tracker:` section (unknown keys are errors, every key required,
  /// each value range-checked); throws core::ConfigError naming file, key and line.
  static TrackerParams fromConfig(const endoservo::core::ConfigNode& tracker_section);
  /// Throws InvalidInput naming the first parameter out of its range.
  void validate() const;
};

class AsmsTracker {
 public:
  explicit AsmsTracker(TrackerParams params = {});
  ~AsmsTracker();
  AsmsTracker(AsmsTracker&&) noexcept;
  AsmsTracker& operator=(AsmsTracker&&) noexcept;
  AsmsTracker(const AsmsTracker&) = delete;
  AsmsTracker& operator=(const AsmsTracker&) = delete;

  /// Builds the target model from `box` on `frame`. Throws InvalidInput for a zero-size or NaN
  /// box, a box not entirely inside the image, or a frame without data.
  void init(const ImageView& frame, const Box& box);
  /// Tracks into `frame` (same size and format as at init, else InvalidInput). The box is
  /// always finite and inside the image; a target that left the image is kLost.
  TrackResult update(const ImageView& frame);
  /// The planned route as a prior: the tip lies in that vessel, so a fix farther from the
  /// route's centreline (image px, at least two points) than half `vessel_width_px`, plus the
  /// last frame's motion and half the box, is not the tip: it is refused, the status is kLost
  /// and status_text says it was off the route. Throws InvalidInput for fewer than two points,
  /// a non-finite point or a width that is not positive.
  void setRoute(const std::vector<PointPx>& centreline_px, double vessel_width_px);
  /// No route known: every candidate is judged on the image alone.
  void clearRoute();
  bool initialised() const;
  const TrackerParams& params() const;
  /// The result of the last update (or the init box with similarity 1).
  const TrackResult& lastResult() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace endoservo::tracking
