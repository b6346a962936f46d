// Marker centring: the blob's centroid each frame, a wider search after a jump.
#include "marker_locator.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::tracking {

namespace {

// The window around each start is this share of the box's larger side (half side), and never
// less than this many marker spreads, so the blob is inside it after the motion of a frame.
constexpr double kMarkerWindowShare = 0.6;
constexpr double kMarkerWindowSpreads = 3.0;
// A fix weaker than this (contrast share times pixel share, see marker.hpp) is low confidence:
// a blurred, half-hidden or half-left marker. A jump found by the wide search needs a little
// less than that (a fast push blurs the marker to about half its contrast) but is reported
// low confidence for its frame.
constexpr double kMarkerLowStrength = 0.5;
constexpr double kMarkerJumpStrength = 0.45;
// The predicted start replaces the mean-shift start only when its blob is this much stronger.
constexpr double kMarkerStartGain = 0.1;
// The predicted start is worth a second centring only when it is farther than this (px) plus
// a quarter of the window from the mode: nearer, it is the same window.
constexpr double kMinPredictionPx = 1.0;
// A fix with less than this share of the marker's contrast is checked by the wide search: a
// sharp marker keeps ~1, the shaft alone on a bare background has ~0.65 (config/sim.yaml's
// wire 85 and coil 40 on 170), a blurred marker ~0.5.
constexpr double kMarkerDoubtContrastShare = 0.9;
// Two fixes closer than this many marker spreads are the same blob.
constexpr double kMarkerSameBlobSpreads = 2.0;
// A blob elsewhere with this much more contrast than a doubtful fix is the marker.
constexpr double kMarkerDarkerGain = 1.15;

}  // namespace

bool MarkerLocator::init(const ImageView& frame, const Box& box) {
  model_ = marker::detect(frame, box, params_.background_margin);
  return model_.present;
}

double MarkerLocator::windowPx(double s) const {
  return std::max(kMarkerWindowShare * s * 2.0 * std::max(search_.a0(), search_.b0()),
                  kMarkerWindowSpreads * model_.spread_px);
}

/// Centres on the marker from the box centre (x, y); returns the fix in box-centre terms.
marker::MarkerFix MarkerLocator::centre(const ImageView& frame, double s, double x, double y,
                                        double radius) const {
  marker::MarkerFix f =
      marker::centre(frame, model_, x - s * model_.offset_x, y - s * model_.offset_y, radius);
  f.x += s * model_.offset_x;
  f.y += s * model_.offset_y;
  return f;
}

marker::MarkerFix MarkerLocator::search(const ImageView& frame, double s, double x, double y,
                                        double radius) const {
  marker::MarkerFix f = marker::search(frame, model_, x - s * model_.offset_x,
                                       y - s * model_.offset_y, radius, windowPx(s));
  f.x += s * model_.offset_x;
  f.y += s * model_.offset_y;
  return f;
}

LocatorResult MarkerLocator::locate(const ImageView& frame, const TargetState& last) {
  // The scale is kept: the marker, not the histogram of the box around it, is the target.
  LocatorResult r = fromStep(search_.step(frame, last.pose, /*adapt_scale=*/false));
  search_.refine(frame, r.pose);
  r.doubtful = false;
  const double px = last.pose.cx + last.vx_px, py = last.pose.cy + last.vy_px;
  marker::MarkerFix fix = fromModeOrPrediction(frame, r.pose, px, py);
  if (params_.reacquire) fix = checkForJump(frame, r.pose.s, px, py, fix, r.doubtful);
  r.found = fix.found;
  r.strength = fix.strength;
  if (fix.found) {
    r.pose.cx = fix.x;
    r.pose.cy = fix.y;
    search_.clampInside(r.pose.cx, r.pose.cy);
  }
  return r;
}

/// The blob from the mean-shift mode and from the constant-velocity prediction (px, py).
marker::MarkerFix MarkerLocator::fromModeOrPrediction(const ImageView& frame, const Pose& mode,
                                                      double px, double py) const {
  const double r = windowPx(mode.s);
  marker::MarkerFix fix = centre(frame, mode.s, mode.cx, mode.cy, r);
  if (std::hypot(px - mode.cx, py - mode.cy) > kMinPredictionPx + 0.25 * r) {
    const marker::MarkerFix predicted = centre(frame, mode.s, px, py, r);
    if (predicted.found && (!fix.found || predicted.strength > fix.strength + kMarkerStartGain)) {
      return predicted;
    }
  }
  return fix;
}

/// A fix well below the marker's contrast may be the shaft left behind after a jump (on a
/// bare background the shaft alone has 2/3 of the marker's contrast): looks wider around the
/// prediction (px, py) too, and takes a stronger blob, or a clearly darker one elsewhere.
marker::MarkerFix MarkerLocator::checkForJump(const ImageView& frame, double s, double px,
                                              double py, const marker::MarkerFix& fix,
                                              bool& jumped) const {
  jumped = false;
  const bool weak = !fix.found || fix.strength < kMarkerLowStrength;
  const bool doubtful = fix.found && fix.contrast < kMarkerDoubtContrastShare * model_.contrast;
  if (!weak && !doubtful) return fix;
  const marker::MarkerFix wide = search(
      frame, s, px, py, params_.reacquire_radius * s * 2.0 * std::max(search_.a0(), search_.b0()));
  // Found elsewhere, not the same blob centred better: a jump, low confidence this frame.
  const bool elsewhere = !fix.found || std::hypot(wide.x - fix.x, wide.y - fix.y) >
                                           kMarkerSameBlobSpreads * model_.spread_px;
  const bool stronger = !fix.found || wide.strength > fix.strength + kMarkerStartGain;
  // A clearly darker blob elsewhere is the marker, and the doubtful fix was the shaft (whose
  // many pixels give it a strength like a blurred marker's).
  const bool darker = doubtful && elsewhere && wide.contrast > kMarkerDarkerGain * fix.contrast;
  if (!wide.found || wide.strength < kMarkerJumpStrength || !(stronger || darker)) return fix;
  jumped = elsewhere;
  return wide;
}

TrackStatus MarkerLocator::status(const LocatorResult& r, double /*similarity*/,
                                  bool in_view) const {
  // The marker says where the tip is, and how sure that is: the histogram's similarity of a
  // box mostly background is high wherever the background looks alike.
  if (!r.found || !in_view) return TrackStatus::kLost;
  if (r.strength < kMarkerLowStrength || r.doubtful) return TrackStatus::kLowConfidence;
  return TrackStatus::kTracking;
}

MeanShift::Search MarkerLocator::reacquire(const ImageView& frame, const Pose& last,
                                           double radius) {
  const double side = last.s * 2.0 * std::max(search_.a0(), search_.b0());
  const marker::MarkerFix f = search(frame, last.s, last.cx, last.cy, radius * side);
  MeanShift::Search found;
  found.pose = last;
  found.found = f.found && f.strength >= kMarkerJumpStrength;
  if (found.found) {
    found.pose.cx = f.x;
    found.pose.cy = f.y;
    search_.clampInside(found.pose.cx, found.pose.cy);
  }
  found.similarity = search_.score(frame, found.pose).similarity;
  return found;
}

}  // namespace endoservo::tracking
