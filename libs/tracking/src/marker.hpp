#pragma once
// The radio-opaque marker of a wire tip: a compact blob darker (or brighter) than anything
// around the operator's box. A histogram of a box much larger than the marker is dominated by
// the background, so the mean-shift mode drifts along the shaft and the vessel walls; where
// the init box holds such a blob, the tracker centres on it each frame (a mean-shift on the
// blob's contrast, with a threshold that follows the frame's own levels, so blur and exposure
// changes do not lose it), and searches for it around the last position after a jump.
//
// Pure functions on an ImageView, reading only the window they are given (clipped to the
// image). Luminance of colour frames is computed per pixel (ITU-R BT.601 weights).
#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking::marker {

/// What the init box showed of its marker.
struct MarkerModel {
  bool present = false;
  bool dark = true;            ///< darker than the surroundings (radio-opaque in fluoroscopy)
  int pixel_count = 0;         ///< pixels of the marker at init
  double contrast = 0.0;       ///< window median minus the marker's mean level at init (grey levels)
  double threshold_share = 0.5;  ///< threshold = marker level + this share of the contrast
  double spread_px = 0.0;      ///< sqrt of the larger eigenvalue of the marker's pixel spread
  double offset_x = 0.0;       ///< box centre minus marker centroid at init, px
  double offset_y = 0.0;
  /// One connected blob holds most of the marker's pixels (a coil), not specks of a dark
  /// texture: centring then follows that blob alone, apart from clips and leads beside it.
  bool solid = false;
  /// Pixels of the marker's blob as centre() sees it in the init frame (0: not measured): a
  /// blob well past this count is the marker merged with a clip or a crossing.
  int centred_pixels = 0;
  /// The blob's level as centre() sees it in the init frame (the mean of its darkest pixels,
  /// dark polarity; < 0: not measured): a blob as dark as this is the marker itself, not
  /// blurred or half-hidden.
  double centred_level = -1.0;
};

/// Looks for a marker in `box` (against the ring `ring_margin` box sizes wide around it):
/// pixels inside the box beyond the ring's extreme levels, enough of them, compact, and near
/// the box's centre.
MarkerModel detect(const ImageView& frame, const Box& box, double ring_margin);

/// Result of centring on the marker.
struct MarkerFix {
  bool found = false;
  double x = 0.0, y = 0.0;   ///< marker centroid, px
  double contrast = 0.0;     ///< contrast seen now against the window's median (grey levels)
  double level = 0.0;        ///< mean level of its darkest pixels (dark polarity)
  int pixels = 0;            ///< pixels past the threshold now
  /// The contrast against the window's background (the median, or where the wire fills half
  /// the window and the blob is as dark as at init, the levels past the wire's) / model
  /// contrast, times the share of the model's pixel count seen (capped at 1): how marker-like
  /// the window's blob is, in [0, 1].
  double strength = 0.0;
  /// The blob does not pass through the centring window: not a lead running through it, nor
  /// merged with one (the marker's own wire leaves the window at one place).
  bool standalone = false;
};

/// Iterates the blob centroid from (x, y) in a square window of half side `radius_px`.
MarkerFix centre(const ImageView& frame, const MarkerModel& model, double x, double y,
                 double radius_px);

/// Searches a square window of half side `radius_px` around (x, y) for the most marker-like
/// blob (the darkest marker-sized patch, nearer ones preferred), then centres on it with a
/// window of half side `centre_radius_px` (as centre()). Patches within `exclude_r_px` of
/// (exclude_x, exclude_y) are not taken (a blob already judged, to look for another).
MarkerFix search(const ImageView& frame, const MarkerModel& model, double x, double y,
                 double radius_px, double centre_radius_px, double exclude_x = 0.0,
                 double exclude_y = 0.0, double exclude_r_px = 0.0);

}  // namespace endoservo::tracking::marker
