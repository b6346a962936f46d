// Marker centring: the blob's centroid each frame, a wider search after a jump.
#include "marker_locator.hpp"

#include <algorithm>
#include <cmath>

#include "pixel_levels.hpp"
#include "wire_trace.hpp"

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
// Ranking the blobs from the three starts: a blob standing alone in its window gains this
// much strength, and one a box size from the prediction loses this much.
constexpr double kStandaloneBonus = 0.2;
constexpr double kPredictionDistanceCost = 0.5;
// A blob within this share of the centring window of the prediction is at the prediction.
constexpr double kAtPredictionShare = 0.25;
// A fix with less than this share of the marker's contrast is checked by the wide search: a
// sharp marker keeps ~1, the shaft alone on a bare background has ~0.65 (config/sim.yaml's
// wire 85 and coil 40 on 170), a blurred marker ~0.5.
constexpr double kMarkerDoubtContrastShare = 0.9;
// Two fixes closer than this many marker spreads are the same blob.
constexpr double kMarkerSameBlobSpreads = 2.0;
// A blob elsewhere with this much more contrast than a doubtful fix is the marker.
constexpr double kMarkerDarkerGain = 1.15;
// The shaft: the darkest of this many directions on a circle this many marker spreads plus
// px from the marker's centroid (beyond its end), at least this much darker than the circle's
// median; the wire's threshold lies this share of that contrast above the darkest level.
constexpr int kShaftSamples = 32;
constexpr double kShaftRadiusSpreads = 2.5;
constexpr double kShaftRadiusPx = 3.0;
constexpr double kMinShaftContrastGrey = 10.0;
constexpr double kShaftThresholdShare = 0.5;
// The far side of a blob: the samples within this many of the opposite of its shaft (45 deg).
constexpr int kFarSideSamples = 4;
// A wire on the far side is nearly as dark as the shaft: within this share of the contrast
// (a contrast-filled lumen there is not a wire).
constexpr double kFarSideWireShare = 0.3;
// A walk back from a blob reaches the tip's wire when this many of its points in a row lie on
// the last tip's shaft walk: running along it (a crossing lead meets it at one or two).
constexpr int kMergePoints = 4;
// A blob is on the traced wire when within this many marker spreads plus px of the walk.
constexpr double kOnWireSpreads = 2.0;
constexpr double kOnWirePx = 3.0;
// The walks back along the shafts go this many box sizes past the distance between the blobs.
constexpr double kShaftWalkBoxes = 1.5;
// The marker found ahead on the wire is centred in a window of this many spreads (half side):
// small enough that the crossing the tip has just passed is outside it.
constexpr double kAheadWindowSpreads = 1.5;
// The walk ahead is made only while the tip moves at least this fast (px per frame), and when
// the wire ahead heads within 60 degrees of that motion (the cosine).
constexpr double kAheadMinSpeedPx = 1.0;
constexpr double kAheadMinCos = 0.5;
// The marker ahead is taken with at least this strength (a pale marker beside a crossing).
constexpr double kAheadMinStrength = 0.1;
// A weak fix farther than this many marker spreads from the prediction was drawn there by a
// darker blob (a crossing); it is centred again in a window of this many spreads (half side)
// at the prediction. 1.5 spreads or more leaves val_crossings' tip on a crossing for a frame.
constexpr double kSlideSpreads = 1.0;
constexpr double kHeldWindowSpreads = 1.5;
// A cell of the search after a loss is searched in a window of this many box sizes (half
// side) around its centre: the cells lie a box apart, so a marker across two lies whole in one.
constexpr double kScanWindowBoxes = 0.75;
// A blob's own wire, walked from it, runs at least this many box sizes.
constexpr double kOwnWireBoxes = 0.75;

}  // namespace

bool MarkerLocator::init(const ImageView& frame, const Box& box) {
  model_ = marker::detect(frame, box, params_.background_margin);
  shaft_ = Shaft{};
  if (model_.present) {
    const double mx = box.cx - model_.offset_x, my = box.cy - model_.offset_y;
    const marker::MarkerFix at_init = marker::centre(frame, model_, mx, my, windowPx(1.0));
    model_.centred_pixels = at_init.pixels;
    model_.centred_level = at_init.found ? at_init.level : -1.0;
    lookForShaft(frame, mx, my, 0.0, 0.0);
  }
  return model_.present;
}

/// The wire leaving the marker at (mx, my): the darkest direction on a circle just beyond the
/// marker, when it is darker than the circle's median by a wire's contrast.
MarkerLocator::Shaft MarkerLocator::shaftAt(const ImageView& frame, double mx,
                                            double my) const {
  Shaft found;
  const double radius = kShaftRadiusSpreads * model_.spread_px + kShaftRadiusPx;
  double levels_on_circle[kShaftSamples];
  double darkest = 1e300;
  int darkest_k = -1;
  for (int k = 0; k < kShaftSamples; ++k) {
    const double a = 2.0 * M_PI * k / kShaftSamples;
    const int x = static_cast<int>(std::floor(mx + radius * std::cos(a)));
    const int y = static_cast<int>(std::floor(my + radius * std::sin(a)));
    if (x < 0 || y < 0 || x >= frame.width || y >= frame.height) return found;
    levels_on_circle[k] = wire_trace::crossLevel(frame, model_.dark, x, y);
    if (levels_on_circle[k] < darkest) {
      darkest = levels_on_circle[k];
      darkest_k = k;
    }
  }
  double sorted[kShaftSamples];
  std::copy(levels_on_circle, levels_on_circle + kShaftSamples, sorted);
  std::nth_element(sorted, sorted + kShaftSamples / 2, sorted + kShaftSamples);
  const double median = sorted[kShaftSamples / 2];
  if (darkest_k < 0 || median - darkest < kMinShaftContrastGrey) return found;
  const double a = 2.0 * M_PI * darkest_k / kShaftSamples;
  found.known = true;
  found.dx = std::cos(a);
  found.dy = std::sin(a);
  found.threshold = darkest + kShaftThresholdShare * (median - darkest);
  found.ends_wire = true;
  for (int k = 0; k < kShaftSamples; ++k) {
    const int apart = std::abs(k - darkest_k);
    const int around = std::min(apart, kShaftSamples - apart);  // samples between the two
    if (around >= kShaftSamples / 2 - kFarSideSamples &&
        levels_on_circle[k] <= darkest + kFarSideWireShare * (median - darkest)) {
      found.ends_wire = false;
    }
  }
  return found;
}

void MarkerLocator::lookForShaft(const ImageView& frame, double mx, double my, double vx,
                                 double vy) {
  const Shaft s = shaftAt(frame, mx, my);
  // A pushed tip moves away from its shaft: a "shaft" ahead of the motion is the wire's own
  // pale end beyond the marker or a lead, not the wire behind it.
  const double speed = std::hypot(vx, vy);
  const bool ahead_of_motion = speed >= kAheadMinSpeedPx && s.dx * vx + s.dy * vy > 0.0;
  if (s.known && !ahead_of_motion) shaft_ = s;
}

/// Whether the blob at (x, y) (box centre) is joined to the wire the tip was on: the walk back
/// along its own shaft meets the walk back along the last tip's shaft (a J tip's hook moves off
/// the old tip's place, the shaft behind it stays in the vessel). A clip has no shaft, and a
/// lead's shaft runs elsewhere.
bool MarkerLocator::onWireFromLastTip(const ImageView& frame, const Pose& last, double x,
                                      double y) const {
  if (!shaft_.known) return false;
  const double mx = last.cx - last.s * model_.offset_x, my = last.cy - last.s * model_.offset_y;
  const double tx = x - last.s * model_.offset_x, ty = y - last.s * model_.offset_y;
  const Shaft theirs = shaftAt(frame, tx, ty);
  if (!theirs.known || !theirs.ends_wire) return false;
  const double side = last.s * 2.0 * std::max(search_.a0(), search_.b0());
  const double tolerance = kOnWireSpreads * model_.spread_px + kOnWirePx;
  const wire_trace::Trace old_shaft = wire_trace::walk(
      frame, model_.dark, mx, my, shaft_.dx, shaft_.dy, shaft_.threshold, kShaftWalkBoxes * side);
  const wire_trace::Trace new_shaft =
      wire_trace::walk(frame, model_.dark, tx, ty, theirs.dx, theirs.dy, theirs.threshold,
                       std::hypot(tx - mx, ty - my) + kShaftWalkBoxes * side);
  int in_a_row = 0;
  for (int i = 0; i < new_shaft.count; ++i) {
    const wire_trace::Point& p = new_shaft.points[static_cast<size_t>(i)];
    const bool on = std::hypot(p.x - mx, p.y - my) <= tolerance ||
                    wire_trace::distanceTo(old_shaft, p.x, p.y) <= tolerance;
    in_a_row = on ? in_a_row + 1 : 0;
    if (in_a_row >= kMergePoints) return true;
  }
  return false;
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

/// The wide search in box-centre terms; `exclude`: a fix whose blob is not to be taken.
marker::MarkerFix MarkerLocator::search(const ImageView& frame, double s, double x, double y,
                                        double radius, const marker::MarkerFix* exclude) const {
  const double ox = s * model_.offset_x, oy = s * model_.offset_y;
  marker::MarkerFix f =
      exclude == nullptr
          ? marker::search(frame, model_, x - ox, y - oy, radius, windowPx(s))
          : marker::search(frame, model_, x - ox, y - oy, radius, windowPx(s), exclude->x - ox,
                           exclude->y - oy, kMarkerSameBlobSpreads * model_.spread_px);
  f.x += s * model_.offset_x;
  f.y += s * model_.offset_y;
  return f;
}

LocatorResult MarkerLocator::locate(const ImageView& frame, const TargetState& last) {
  const double px = last.pose.cx + last.vx_px, py = last.pose.cy + last.vy_px;
  const marker::MarkerFix predicted = centre(frame, last.pose.s, px, py, windowPx(last.pose.s));
  LocatorResult r;
  marker::MarkerFix fix;
  if (standaloneAt(predicted, px, py, windowPx(last.pose.s))) {
    // A strong blob standing alone at the prediction is the tip: the mean-shift's mode, a
    // start for the search elsewhere, is not needed (it costs most of a frame).
    r.pose = last.pose;
    r.found = true;
    fix = predicted;
  } else {
    // The scale is kept: the marker, not the histogram of the box around it, is the target.
    r = fromStep(search_.step(frame, last.pose, /*adapt_scale=*/false));
    search_.refine(frame, r.pose);
    fix = fromModeOrPrediction(frame, r.pose, last.pose, predicted, px, py);
  }
  r.doubtful = false;
  r.why = "marker centred";
  if (params_.reacquire) {
    fix = checkForJump(frame, r.pose.s, last.pose, px, py, fix, r.doubtful, r.why);
  }
  // A weak fix kept where no jump is taken: held at the prediction when drawn off it.
  if (!r.doubtful) fix = heldAtPrediction(frame, last.pose.s, px, py, fix, r.why);
  if (fix.found && !r.doubtful && fix.strength >= kMarkerLowStrength) {
    lookForShaft(frame, fix.x - r.pose.s * model_.offset_x, fix.y - r.pose.s * model_.offset_y,
                 last.vx_px, last.vy_px);
  }
  r.found = fix.found;
  r.strength = fix.strength;
  if (fix.found) {
    r.pose.cx = fix.x;
    r.pose.cy = fix.y;
    search_.clampInside(r.pose.cx, r.pose.cy);
  }
  return r;
}

bool MarkerLocator::standaloneAt(const marker::MarkerFix& f, double px, double py,
                                 double window_px) const {
  return f.found && f.standalone && f.strength >= kMarkerLowStrength &&
         std::hypot(f.x - px, f.y - py) <= kAtPredictionShare * window_px;
}

/// The blob from the constant-velocity prediction (px, py; `predicted`, centred already), the
/// last place and the mean-shift mode: the most marker-like, standing alone in its window (not
/// a lead running through it), nearest the prediction. The mode alone is pulled by leads and
/// shadows around a box that is mostly background, so it is one start of three.
marker::MarkerFix MarkerLocator::fromModeOrPrediction(const ImageView& frame, const Pose& mode,
                                                      const Pose& last,
                                                      const marker::MarkerFix& predicted,
                                                      double px, double py) const {
  const double r = windowPx(mode.s);
  const double side = mode.s * 2.0 * std::max(search_.a0(), search_.b0());
  const double starts[2][2] = {{last.cx, last.cy}, {mode.cx, mode.cy}};
  marker::MarkerFix best;
  double best_score = -1e300;
  const auto rank = [&](const marker::MarkerFix& f) {
    if (!f.found) return;
    const double score = f.strength + (f.standalone ? kStandaloneBonus : 0.0) -
                         kPredictionDistanceCost * std::hypot(f.x - px, f.y - py) / side;
    if (score > best_score) {
      best_score = score;
      best = f;
    }
  };
  rank(predicted);
  for (const auto& st : starts) rank(centre(frame, mode.s, st[0], st[1], r));
  return best;
}

/// A weak fix that the centring drew away from the prediction (px, py) by more than the
/// marker's spread, to a darker blob (a lead's crossing the tip is meeting or leaving): the
/// blob centred in a window of the marker's size at the prediction when that stays there and
/// is at least as marker-like; where it is drawn away too, the prediction itself. Either is a
/// weak fix (low confidence): the servo does not act on it.
marker::MarkerFix MarkerLocator::heldAtPrediction(const ImageView& frame, double s, double px,
                                                  double py, const marker::MarkerFix& fix,
                                                  const char*& why) const {
  if (!fix.found || fix.strength >= kMarkerLowStrength) return fix;
  const double reach = kSlideSpreads * model_.spread_px;
  if (std::hypot(fix.x - px, fix.y - py) <= reach) return fix;
  const marker::MarkerFix held = centre(frame, s, px, py, kHeldWindowSpreads * model_.spread_px);
  if (!held.found || std::hypot(held.x - px, held.y - py) > reach) {
    marker::MarkerFix at_prediction = fix;
    at_prediction.x = px;
    at_prediction.y = py;
    why = "marker weak, at the prediction: the centring is drawn to a darker blob";
    return at_prediction;
  }
  if (held.strength < fix.strength) return fix;
  why = "marker weak, centred at the prediction: the wider centring is drawn to a darker blob";
  return held;
}

/// The tip ahead of a weak fix along the last tip's own wire: the walk from the last tip away
/// from its shaft (the way the tip moves when pushed) goes straight on over a crossing and ends
/// where the wire does; the marker is centred just behind that end.
marker::MarkerFix MarkerLocator::aheadOnWire(const ImageView& frame, double s, const Pose& last,
                                             double vx, double vy) const {
  marker::MarkerFix none;
  // The wire ahead leads where the tip was moving: a shaft taken from a crossing lead does not.
  const double speed = std::hypot(vx, vy);
  if (!shaft_.known || speed < kAheadMinSpeedPx ||
      -(shaft_.dx * vx + shaft_.dy * vy) < kAheadMinCos * speed) {
    return none;
  }
  const double side = s * 2.0 * std::max(search_.a0(), search_.b0());
  const double mx = last.cx - s * model_.offset_x, my = last.cy - s * model_.offset_y;
  const wire_trace::Trace ahead =
      wire_trace::walk(frame, model_.dark, mx, my, -shaft_.dx, -shaft_.dy, shaft_.threshold,
                       params_.reacquire_radius * side);
  if (!ahead.free_end) return none;
  const double bx = ahead.end.x - model_.spread_px * ahead.dir_x;
  const double by = ahead.end.y - model_.spread_px * ahead.dir_y;
  marker::MarkerFix f = centre(frame, s, bx + s * model_.offset_x, by + s * model_.offset_y,
                               kAheadWindowSpreads * model_.spread_px);
  return f;
}

/// A fix well below the marker's contrast may be the shaft left behind after a jump (on a
/// bare background the shaft alone has 2/3 of the marker's contrast): looks wider around the
/// prediction (px, py) too, and takes a stronger blob, or a clearly darker one elsewhere, only
/// when the wire traced from the last tip reaches it: a clip or a lead's crossing is not
/// joined to the tip's wire, and never replaces a fix that is still on it.
marker::MarkerFix MarkerLocator::checkForJump(const ImageView& frame, double s, const Pose& last,
                                              double px, double py,
                                              const marker::MarkerFix& fix, bool& jumped,
                                              const char*& why) const {
  jumped = false;
  const bool weak = !fix.found || fix.strength < kMarkerLowStrength;
  const bool doubtful = fix.found && fix.contrast < kMarkerDoubtContrastShare * model_.contrast;
  if (!weak && !doubtful) return fix;
  // A strong blob standing alone where the motion puts it is the marker, a little pale: the
  // shaft left behind after a jump runs through the window, a crossing's lead too.
  if (!weak && standaloneAt(fix, px, py, windowPx(s))) return fix;
  const double radius = params_.reacquire_radius * s * 2.0 * std::max(search_.a0(), search_.b0());
  marker::MarkerFix wide = search(frame, s, px, py, radius);
  if (weak && fix.found && std::hypot(wide.x - fix.x, wide.y - fix.y) <=
                               kMarkerSameBlobSpreads * model_.spread_px) {
    // The weak fix is the darkest blob around (a lead's crossing): the best other one.
    wide = search(frame, s, px, py, radius, &fix);
  }
  // Found elsewhere, not the same blob centred better: a jump, low confidence this frame.
  const bool elsewhere = !fix.found || std::hypot(wide.x - fix.x, wide.y - fix.y) >
                                           kMarkerSameBlobSpreads * model_.spread_px;
  const bool stronger = !fix.found || wide.strength > fix.strength + kMarkerStartGain;
  // A clearly darker blob elsewhere is the marker, and the doubtful fix was the shaft (whose
  // many pixels give it a strength like a blurred marker's).
  const bool darker = doubtful && elsewhere && wide.contrast > kMarkerDarkerGain * fix.contrast;
  // Where no other blob is taken, a weak fix (the tip has left a crossing that holds the
  // box) gives way to the marker ahead on the last tip's own wire.
  const marker::MarkerFix ahead = weak ? aheadOnWire(frame, s, last, px - last.cx, py - last.cy)
                                       : marker::MarkerFix{};
  const bool ahead_is_fix = fix.found && ahead.found &&
                            std::hypot(ahead.x - fix.x, ahead.y - fix.y) <=
                                kMarkerSameBlobSpreads * model_.spread_px;
  if (ahead_is_fix) {
    why = "marker weak, at the end of the last tip's wire";
    return fix;
  }
  const auto keep = [&]() {
    if (!ahead.found || ahead.strength < kAheadMinStrength) return fix;
    jumped = true;
    why = "jump: the marker ahead on the last tip's wire";
    return ahead;
  };
  if (!wide.found || wide.strength < kMarkerJumpStrength || !(stronger || darker)) return keep();
  if (!elsewhere) {
    why = "marker centred (wide search)";
    return wide;
  }
  if (!onWireFromLastTip(frame, last, wide.x, wide.y)) {
    // Not reached from the last tip's wire: taken only when the fix is weak (no marker where
    // the motion puts it) and the blob ends a wire of its own, as the tip does and a clip
    // does not.
    const double tx = wide.x - s * model_.offset_x, ty = wide.y - s * model_.offset_y;
    const Shaft theirs = shaftAt(frame, tx, ty);
    // Its wire runs on for most of a box (noise beside a clip makes a short one).
    const double side = s * 2.0 * std::max(search_.a0(), search_.b0());
    const bool long_wire =
        theirs.known && wire_trace::walk(frame, model_.dark, tx, ty, theirs.dx, theirs.dy,
                                         theirs.threshold, side)
                                .length_px >= kOwnWireBoxes * side;
    // Nor does a pushed tip jump back against its motion, to where it has been (a crossing
    // it has passed).
    const double vx = px - last.cx, vy = py - last.cy;
    const bool backwards = std::hypot(vx, vy) >= kAheadMinSpeedPx &&
                           (wide.x - last.cx) * vx + (wide.y - last.cy) * vy < 0.0;
    if (!weak || !theirs.known || !theirs.ends_wire || !long_wire || backwards) {
      why = "a marker-like blob refused: not on the wire from the last tip";
      return keep();
    }
    jumped = true;
    why = "jump: a marker ending a wire, the last tip's wire not traced to it";
    return wide;
  }
  jumped = true;
  why = "jump: a stronger marker on the wire from the last tip";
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
                                           bool restart) {
  const double side = last.s * 2.0 * std::max(search_.a0(), search_.b0());
  if (restart) search_.restartScan(scan_, last);
  MeanShift::Search found;
  found.pose = last;
  marker::MarkerFix f;
  for (int k = 0; k < params_.reacquire_starts_per_frame; ++k) {
    PointPx at{last.cx, last.cy};
    if (k > 0 && !scan_.next(at)) break;
    ++found.starts;
    const marker::MarkerFix cell = search(frame, last.s, at.x, at.y, kScanWindowBoxes * side);
    if (cell.found && (!f.found || cell.strength > f.strength)) f = cell;
  }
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
