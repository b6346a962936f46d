// Tip search: the walk along the wire to its free end each frame.
#include "wire_tip_locator.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::tracking {

namespace {

// A tip whose contrast is below this share of the init's is low confidence (faint or
// half-hidden), as a marker of that strength is.
constexpr double kTipLowStrength = 0.5;
// The walk from the init box in the init frame must put the box back within this many px.
constexpr double kSelfFollowPx = 2.0;

}  // namespace

bool WireTipLocator::init(const ImageView& frame, const Box& box) {
  model_ = wire_tip::detect(frame, box, params_.background_margin);
  if (!model_.present) return false;
  startFromModel();
  // A tip the walk cannot find again in its own init frame is no tip: the lines in the box
  // end within the search window beyond it (a figure's legs, not a wire's shaft running on).
  Pose at{box.cx, box.cy, 1.0};
  const wire_tip::TipFix again = follow(frame, at, box.cx, box.cy, 0.0);
  startFromModel();  // the first frame starts from the init box's wire, not the walk's
  return again.found && std::hypot(at.cx - box.cx, at.cy - box.cy) <= kSelfFollowPx;
}

void WireTipLocator::startFromModel() {
  shaft_dx_ = model_.exit_dx;
  shaft_dy_ = model_.exit_dy;
  axis_dx_ = model_.axis_dx;
  axis_dy_ = model_.axis_dy;
}

LocatorResult WireTipLocator::locate(const ImageView& frame, const TargetState& last) {
  // From the constant-velocity prediction: the mean-shift mode slides along the shaft. The
  // scale is kept, so the mode is needed only where no tip is found (the box stays at it).
  LocatorResult r;
  r.pose = last.pose;
  const wire_tip::TipFix f = follow(frame, r.pose, last.pose.cx + last.vx_px,
                                    last.pose.cy + last.vy_px,
                                    std::hypot(last.vx_px, last.vy_px));
  if (!f.found) r = fromStep(search_.step(frame, last.pose, /*adapt_scale=*/false));
  search_.refine(frame, r.pose);
  r.found = f.found;
  r.strength = f.strength;
  r.doubtful = f.clamped;
  return r;
}

/// The free end around the box centre (px, py) predicted by the motion, no farther than the
/// motion (v_px a frame) and tip_search_length box sizes allow; moves `box` there when found.
wire_tip::TipFix WireTipLocator::follow(const ImageView& frame, Pose& box, double px, double py,
                                        double v_px) {
  const double side = 2.0 * box.s * std::max(search_.a0(), search_.b0());
  const double jump = params_.tip_search_length * side + v_px;
  // The predicted tip: the box centre less the offset turned with last frame's wire axis.
  double bx = 0.0, by = 0.0;
  wire_tip::boxCentre(0.0, 0.0, axis_dx_, axis_dy_, model_.offset_along, model_.offset_across,
                      box.s, bx, by);
  const wire_tip::TipFix f = wire_tip::follow(frame, model_, px - bx, py - by, shaft_dx_,
                                              shaft_dy_, 0.5 * side + jump, jump);
  if (f.found) {
    wire_tip::boxCentre(f.x, f.y, f.axis_dx, f.axis_dy, model_.offset_along,
                        model_.offset_across, box.s, box.cx, box.cy);
    search_.clampInside(box.cx, box.cy);
    shaft_dx_ = f.exit_dx;
    shaft_dy_ = f.exit_dy;
    axis_dx_ = f.axis_dx;
    axis_dy_ = f.axis_dy;
  }
  return f;
}

TrackStatus WireTipLocator::status(const LocatorResult& r, double similarity,
                                   bool in_view) const {
  if (!r.found || !in_view) return TrackStatus::kLost;
  if (r.doubtful || r.strength < kTipLowStrength ||
      similarity < params_.low_confidence_similarity) {
    return TrackStatus::kLowConfidence;
  }
  return TrackStatus::kTracking;
}

}  // namespace endoservo::tracking
