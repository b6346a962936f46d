#include "endoservo/servo/branch_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace endoservo::servo {

namespace {
// A tip this much nearer to another branch's centreline than to the route's is in that
// branch: three times the tracked tip's jitter of about a pixel, and less than half the
// lumen of the narrowest vessel at 512 px (1 mm, 3 px wide, on each side of the parting).
constexpr double kNearerPx = 3.0;
// ... and at least this far from the route's centreline: a J tip on the route's own branch
// lies within its lumen's radius of it (2-13 px from 512 to 1024 px), on the outer wall of a
// bend; a tip beside the parting of two narrow branches is not yet in either.
constexpr double kOffRoutePx = 6.0;
// ... and nearest to a point of the other branch at least this far along it from where it
// parts: at the parting itself the two lumens are one, and a J tip swung towards it there
// is not in the other branch.
constexpr double kIntoBranchPx = 5.0;

// The direction a branch's stub goes on in past its end: its chord over this much (px).
constexpr double kEndChordPx = 5.0;

struct OnPolyline {
  double distance_px = std::numeric_limits<double>::infinity();
  double along_px = 0.0;  ///< arc length of the nearest point from the polyline's start
};

/// The point of `line` nearest to p (no allocation: this runs every control period).
OnPolyline nearestOn(const std::vector<PointPx>& line, const PointPx& p) {
  OnPolyline best;
  double start = 0.0;
  for (size_t i = 1; i < line.size(); ++i) {
    const PointPx a = line[i - 1], ab = line[i] - line[i - 1];
    const double len = ab.norm();
    if (len < 1e-9) continue;
    const double f = std::clamp((p - a).dot(ab) / (len * len), 0.0, 1.0);
    const double d = (a + f * ab - p).norm();
    if (d < best.distance_px) best = {d, start + f * len};
    start += len;
  }
  return best;
}

/// Arc length along `line` of p's nearest point `on`, carried on past the line's end along its
/// last kEndChordPx (the roadmap's stub ends a few vessel widths out; the branch goes on; a
/// chord, as the stub steps from pixel to pixel).
double alongCarriedOn(const std::vector<PointPx>& line, const PointPx& p, const OnPolyline& on, double length_px) {
  if (line.size() < 2 || on.along_px < length_px - 1e-9) return on.along_px;
  size_t from = line.size() - 2;
  while (from > 0 && (line.back() - line[from]).norm() < kEndChordPx) --from;
  const PointPx last = line.back() - line[from];
  const double n = last.norm();
  return n < 1e-9 ? on.along_px : length_px + std::max(0.0, (p - line.back()).dot(last) / n);
}

double lengthOf(const std::vector<PointPx>& line) {
  double l = 0.0;
  for (size_t i = 1; i < line.size(); ++i) l += (line[i] - line[i - 1]).norm();
  return l;
}
}  // namespace

void BranchCheck::newRoute() {
  entries_at_.clear();
  entries_ = 0;
  pullback_.reset();
  candidate_.reset();
}

std::optional<BranchEntry> BranchCheck::entered(const Route& route, double s_px, const PointPx& tip_px,
                                                double route_distance_px, double gate_px) {
  const std::optional<BranchEntry> near = nearerTo(route, s_px, tip_px, route_distance_px, gate_px);
  if (!near) {
    candidate_.reset();
    return std::nullopt;
  }
  // In a wide junction whose route cuts the corner the tip reaches the far side of the parent
  // vessel, beside a branch's stub, before it turns into the route's branch: it is in the
  // other branch once it goes on along it, not while it stands at its mouth.
  if (!candidate_ || candidate_->bifurcation != near->bifurcation || candidate_->branch != near->branch) {
    candidate_ = Candidate{near->bifurcation, near->branch, near->into_px};
    return std::nullopt;
  }
  candidate_->least_into_px = std::min(candidate_->least_into_px, near->into_px);
  if (near->into_px < candidate_->least_into_px + kAdvancePx) return std::nullopt;
  candidate_.reset();
  return near;
}

std::optional<BranchEntry> BranchCheck::nearerTo(const Route& route, double s_px, const PointPx& tip_px,
                                                double route_distance_px, double gate_px) const {
  if (route_distance_px < kOffRoutePx) return std::nullopt;
  const auto& bifs = route.bifurcations();
  for (size_t k = 0; k < bifs.size(); ++k) {
    for (const auto& branch : bifs[k].other_branches_px) {
      const double reach_px = lengthOf(branch);
      if (s_px < bifs[k].at_px - gate_px || s_px > bifs[k].at_px + gate_px + reach_px) continue;
      const OnPolyline on = nearestOn(branch, tip_px);
      // The other branch's centreline begins where it parts from the route's (the roadmap's
      // junction radius away): a tip nearer to it, and at least that far from the route's
      // centreline, is past the parting, in that lumen; a J tip on the outer wall of its own
      // lumen lies nearer to the route's.
      double parted_px = 0.0;
      route.project(branch.front(), 0.0, route.length(), &parted_px);
      if (on.along_px < kIntoBranchPx || route_distance_px < parted_px ||
          on.distance_px + kNearerPx > route_distance_px)
        continue;
      return BranchEntry{static_cast<int>(k), alongCarriedOn(branch, tip_px, on, reach_px),
                         route_distance_px - on.distance_px, static_cast<int>(&branch - bifs[k].other_branches_px.data())};
    }
  }
  return std::nullopt;
}

std::optional<std::string> BranchCheck::start(const BranchEntry& entry, double entry_at_px, double to_px,
                                              double push_mm) {
  const size_t k = static_cast<size_t>(entry.bifurcation);
  if (entries_at_.size() <= k) entries_at_.resize(k + 1, 0);
  ++entries_;
  if (++entries_at_[k] > kMaxEntries) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(0);
    os << "entered a branch the route does not take " << entries_at_[k] << " times at the bifurcation at "
       << entry_at_px << " px along the route";
    return os.str();
  }
  pullback_ = Pullback{entry.bifurcation, to_px, push_mm};
  return std::nullopt;
}

PullbackStep BranchCheck::pull(double progress_px, double push_mm) {
  const Pullback p = *pullback_;  // a copy: the pull back may end below
  if (auto end = pullbackEnd(progress_px, p.to_px, p.start_push_mm - push_mm, params_.max_pullback_mm,
                             "in a branch the route does not take")) {
    pullback_.reset();
    return *end;
  }
  PullbackStep step;
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(0);
  os << "in a branch the route does not take (entry " << entries_at_[static_cast<size_t>(p.bifurcation)]
     << " at bifurcation " << p.bifurcation + 1 << "): pulling back to " << p.to_px << " px (at " << progress_px
     << " px)";
  step.note = os.str();
  step.wanted = Eigen::Vector2d(-params_.pullback_mm_s, 0.0);
  return step;
}

}  // namespace endoservo::servo
