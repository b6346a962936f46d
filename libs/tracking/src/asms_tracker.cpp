// The ASMS tracker: one locator chosen at init (marker, wire tip, or the paper's histogram
// mean-shift alone), the loss and re-acquisition around it, and the checks of its inputs.
#include "endoservo/tracking/asms_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "endoservo/tracking/image_view.hpp"
#include "histogram_locator.hpp"
#include "locator.hpp"
#include "marker_locator.hpp"
#include "mean_shift.hpp"
#include "wire_tip_locator.hpp"

namespace endoservo::tracking {

namespace {

// Share of the last velocity kept when a frame's displacement updates it (px per frame).
constexpr double kVelocityKeepTracking = 0.3;
constexpr double kVelocityKeepDoubtful = 0.8;

std::string boxText(const Box& b) {
  return "(cx=" + std::to_string(b.cx) + ", cy=" + std::to_string(b.cy) +
         ", w=" + std::to_string(b.width) + ", h=" + std::to_string(b.height) + ")";
}

/// Throws InvalidInput unless `box` is finite, at least a pixel, and inside `frame` enough.
void checkInitBox(const ImageView& frame, const Box& box, double min_visible_fraction) {
  if (!std::isfinite(box.cx) || !std::isfinite(box.cy) || !std::isfinite(box.width) ||
      !std::isfinite(box.height)) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) + " has a NaN or infinite value");
  }
  if (box.width < 1.0 || box.height < 1.0) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) +
                       " is smaller than one pixel (zero-size box)");
  }
  const double vis = visibleFraction(box.cx, box.cy, box.width, box.height, frame.width,
                                     frame.height);
  if (vis < min_visible_fraction || vis <= 0.0) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) + " is outside the " +
                       std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                       " image (" + std::to_string(vis * 100.0) + " % of it inside)");
  }
}

}  // namespace

struct AsmsTracker::Impl {
  explicit Impl(const TrackerParams& p) : params(p), search(p) {}

  TrackerParams params;
  MeanShift search;
  std::unique_ptr<Locator> locator;
  bool initialised = false;
  TargetState state;
  bool lost = false;
  int frames_lost = 0;
  TrackResult last;

  /// The marker where the box holds one (a marker is the tip: no walk along the wire is
  /// needed where one is seen), else the wire's free end, else the histogram alone.
  void chooseLocator(const ImageView& frame, const Box& box) {
    if (params.marker_centring) {
      locator = std::make_unique<MarkerLocator>(params, search);
      if (locator->init(frame, box)) return;
    }
    if (params.tip_search) {
      locator = std::make_unique<WireTipLocator>(params, search);
      if (locator->init(frame, box)) return;
    }
    locator = std::make_unique<HistogramLocator>(params, search);
    locator->init(frame, box);
  }

  /// Enough of the box at `at` is inside the image, and the motion since the last frame does
  /// not carry it out (a box at the border whose prediction leaves: the target is leaving).
  bool inView(const Pose& at) const {
    const double vis = search.visibleAt(at);
    const double dx = at.cx - state.pose.cx, dy = at.cy - state.pose.cy;
    const bool leaving = vis < 1.0 && search.visibleAt(at, dx, dy) < params.min_visible_fraction;
    return vis >= params.min_visible_fraction && !leaving;
  }

  TrackResult makeResult(double similarity, TrackStatus status, int iterations,
                         const char* why) const {
    TrackResult r;
    r.box = search.boxAt(state.pose);
    r.scale = state.pose.s;
    r.similarity = std::clamp(std::isfinite(similarity) ? similarity : 0.0, 0.0, 1.0);
    r.status = status;
    r.iterations = iterations;
    r.status_text = why != nullptr ? why : "";
    return r;
  }

  TrackResult track(const ImageView& frame);
  TrackResult searchAfterLoss(const ImageView& frame);

  /// The planned route's centreline and the vessel's width, px; empty: none.
  std::vector<PointPx> route;
  double route_width_px = 0.0;
  /// Whether a fix at `at` lies off the route: farther from its centreline than half the
  /// vessel's width, the motion of the last frame and half the box.
  bool offRoute(const Pose& at) const {
    if (route.size() < 2) return false;
    double best = 1e300;
    for (size_t i = 1; i < route.size(); ++i) {
      const double ax = route[i - 1].x, ay = route[i - 1].y;
      const double dx = route[i].x - ax, dy = route[i].y - ay;
      const double len2 = dx * dx + dy * dy;
      const double t = len2 > 0.0 ? std::clamp(((at.cx - ax) * dx + (at.cy - ay) * dy) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, std::hypot(at.cx - ax - t * dx, at.cy - ay - t * dy));
    }
    const Box b = search.boxAt(at);
    const double allowed = 0.5 * route_width_px + std::hypot(state.vx_px, state.vy_px) +
                           0.5 * std::max(b.width, b.height);
    return best > allowed;
  }
};

AsmsTracker::AsmsTracker(TrackerParams params) {
  params.validate();
  impl_ = std::make_unique<Impl>(params);
}
AsmsTracker::~AsmsTracker() = default;
AsmsTracker::AsmsTracker(AsmsTracker&&) noexcept = default;
AsmsTracker& AsmsTracker::operator=(AsmsTracker&&) noexcept = default;

void AsmsTracker::init(const ImageView& frame, const Box& box) {
  checkView(frame, "AsmsTracker::init frame");
  Impl& m = *impl_;
  checkInitBox(frame, box, m.params.min_visible_fraction);
  const Box inside{std::clamp(box.cx, 0.5, frame.width - 0.5),
                   std::clamp(box.cy, 0.5, frame.height - 0.5), box.width, box.height};
  if (!m.search.init(frame, inside)) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) +
                       " contains no pixel centre inside the image");
  }
  m.state = TargetState{Pose{inside.cx, inside.cy, 1.0}, 0.0, 0.0};
  m.lost = false;
  m.frames_lost = 0;
  m.chooseLocator(frame, inside);
  m.initialised = true;
  m.last = m.makeResult(1.0, TrackStatus::kTracking, 0, "initialised");
}

TrackResult AsmsTracker::Impl::track(const ImageView& frame) {
  const LocatorResult r = locator->locate(frame, state);
  const MeanShift::Score sc = search.score(frame, r.pose);
  if (offRoute(r.pose)) {
    // Not the tip: the box stays at the last trusted place, and the supervisor holds.
    lost = true;
    frames_lost = 1;
    state.vx_px = state.vy_px = 0.0;
    return makeResult(sc.similarity, TrackStatus::kLost, r.iterations,
                      "lost: the candidate was refused, off the planned route");
  }
  const TrackStatus status = locator->status(r, sc.similarity, inView(r.pose));
  if (status == TrackStatus::kLost) {
    // Search from the last trusted place, not from where the failed frame ended.
    lost = true;
    frames_lost = 1;
    state.vx_px = state.vy_px = 0.0;
  } else {
    // On a low-confidence frame the fix may be pulled (a lead, a clip): the motion keeps most
    // of what it was, so the next prediction still leads to the tip.
    // A jump found by the search (r.doubtful) is the new motion.
    const double keep = status == TrackStatus::kTracking ? kVelocityKeepTracking
                        : r.doubtful                     ? 0.0
                                                         : kVelocityKeepDoubtful;
    state.vx_px = keep * state.vx_px + (1.0 - keep) * (r.pose.cx - state.pose.cx);
    state.vy_px = keep * state.vy_px + (1.0 - keep) * (r.pose.cy - state.pose.cy);
    state.pose = r.pose;
    if (status == TrackStatus::kTracking) search.learn(frame, state.pose, sc);
  }
  const char* why = status == TrackStatus::kLost ? "lost: no target where the motion allows" : r.why;
  return makeResult(sc.similarity, status, r.iterations, why);
}

TrackResult AsmsTracker::Impl::searchAfterLoss(const ImageView& frame) {
  if (!params.reacquire) {
    return makeResult(search.score(frame, state.pose).similarity, TrackStatus::kLost, 0,
                      "lost (re-acquisition off)");
  }
  // Over the whole image, nearest the last trusted place first, a bounded part a frame.
  const MeanShift::Search found = locator->reacquire(frame, state.pose, frames_lost == 1);
  if (!found.found) {
    ++frames_lost;
    return makeResult(found.similarity, TrackStatus::kLost, found.iterations,
                      "lost: no candidate in the search");
  }
  if (offRoute(found.pose)) {
    ++frames_lost;
    return makeResult(found.similarity, TrackStatus::kLost, found.iterations,
                      "lost: the candidate was refused, off the planned route");
  }
  lost = false;
  frames_lost = 0;
  state = TargetState{found.pose, 0.0, 0.0};
  return makeResult(found.similarity, TrackStatus::kTracking, found.iterations,
                    "re-found after a loss");
}

TrackResult AsmsTracker::update(const ImageView& frame) {
  checkView(frame, "AsmsTracker::update frame");
  Impl& m = *impl_;
  if (!m.initialised) throw InvalidInput("AsmsTracker::update: called before init");
  const MeanShift& s = m.search;
  if (frame.width != s.imageWidth() || frame.height != s.imageHeight() ||
      frame.format != s.format()) {
    throw InvalidInput("AsmsTracker::update: frame is " + std::to_string(frame.width) + "x" +
                       std::to_string(frame.height) + " " + toString(frame.format) +
                       ", the tracker was initialised on " + std::to_string(s.imageWidth()) +
                       "x" + std::to_string(s.imageHeight()) + " " + toString(s.format()));
  }
  m.search.beginFrame();  // its plane holds the frame before last
  m.last = m.lost ? m.searchAfterLoss(frame) : m.track(frame);
  m.search.endFrame();
  return m.last;
}

void AsmsTracker::setRoute(const std::vector<PointPx>& centreline_px, double vessel_width_px) {
  if (centreline_px.size() < 2) {
    throw InvalidInput("AsmsTracker::setRoute: the route has " +
                       std::to_string(centreline_px.size()) + " points, at least 2 needed");
  }
  for (size_t i = 0; i < centreline_px.size(); ++i) {
    if (!std::isfinite(centreline_px[i].x) || !std::isfinite(centreline_px[i].y)) {
      throw InvalidInput("AsmsTracker::setRoute: route point " + std::to_string(i) +
                         " is not finite");
    }
  }
  if (!std::isfinite(vessel_width_px) || !(vessel_width_px > 0.0)) {
    throw InvalidInput("AsmsTracker::setRoute: vessel width " + std::to_string(vessel_width_px) +
                       " px is not a positive number");
  }
  impl_->route = centreline_px;
  impl_->route_width_px = vessel_width_px;
}

void AsmsTracker::clearRoute() {
  impl_->route.clear();
  impl_->route_width_px = 0.0;
}

bool AsmsTracker::initialised() const { return impl_->initialised; }
const TrackerParams& AsmsTracker::params() const { return impl_->params; }
const TrackResult& AsmsTracker::lastResult() const { return impl_->last; }

}  // namespace endoservo::tracking
