#include "snap.hpp"

#include <cmath>
#include <string>

#include "text.hpp"

namespace endoservo::roadmap::internal {
namespace {

bool insideMask(const cv::Mat& mask, const PointPx& p) {
  const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
  return x >= 0 && y >= 0 && x < mask.cols && y < mask.rows && mask.at<uint8_t>(y, x) != 0;
}

void requireFinite(const PointPx& tip_px, const PointPx& target_px) {
  if (!tip_px.allFinite()) throw RoadmapError("roadmap plan: the tip position is not finite");
  if (!target_px.allFinite()) throw RoadmapError("roadmap plan: the target position is not finite");
}

OnEdge snapTip(const CentrelineGraph& g, const PlannerParams& params, const PointPx& tip_px) {
  const OnEdge tip = nearestOn(g, tip_px);
  if (!(tip.distance <= params.tip_snap_max_px))
    throw PlanError(PlanError::Why::kTipNotInVessel, tip_px, tip.distance,
                    "roadmap plan: the tip " + fmt(tip_px) + " px is not in a vessel of the roadmap: the nearest "
                    "centreline is " + num(tip.distance) + " px away (at most " + num(params.tip_snap_max_px) + ")");
  return tip;
}

/// A hint (`what` "waypoint N") or the target (`what` "the target").
OnEdge snapStop(const CentrelineGraph& g, const cv::Mat& mask, const PlannerParams& params, const PointPx& q,
                PlanError::Why why, const std::string& what) {
  const OnEdge o = nearestOn(g, q);
  if (!(o.distance <= params.snap_max_px) && !insideMask(mask, q))
    throw PlanError(why, q, o.distance,
                    "roadmap plan: " + what + " " + fmt(q) + " px is not in a vessel: the nearest centreline is " +
                        num(o.distance) + " px away (at most " + num(params.snap_max_px) + ")");
  return o;
}

int componentOf(const CentrelineGraph& g, const OnEdge& o) {
  return g.component[static_cast<size_t>(g.edges[static_cast<size_t>(o.edge)].a)];
}

/// Where the vessels of two parts come closest (the point of part `a`, of part `b`, their
/// distance): near there a vessel broken in the analysis would join them.
std::string breakBetween(const CentrelineGraph& g, int a, int b) {
  double best = 1e300;
  PointPx pa = PointPx::Zero(), pb = PointPx::Zero();
  for (const auto& ea : g.edges) {
    if (g.component[static_cast<size_t>(ea.a)] != a) continue;
    for (const auto& eb : g.edges) {
      if (g.component[static_cast<size_t>(eb.a)] != b) continue;
      for (const PointPx& p : ea.points)
        for (const PointPx& q : eb.points)
          if ((p - q).squaredNorm() < best) {
            best = (p - q).squaredNorm();
            pa = p;
            pb = q;
          }
    }
  }
  if (best >= 1e300) return "";
  return "; the tip's vessels come no nearer to the target's than " + num(std::sqrt(best)) + " px, between " +
         fmt(pa) + " px and " + fmt(pb) + " px (a vessel broken in the roadmap's analysis near there, or apart)";
}

void requireConnected(const CentrelineGraph& g, const SnappedStops& s, const PointPx& tip_px,
                      const PointPx& target_px, const std::vector<PointPx>& hints_px) {
  const int tip_comp = componentOf(g, s.tip);
  for (size_t i = 0; i < s.stops.size(); ++i) {
    if (componentOf(g, s.stops[i]) == tip_comp) continue;
    const bool is_target = i + 1 == s.stops.size();
    const PointPx q = is_target ? target_px : hints_px[i];
    throw PlanError(PlanError::Why::kNotConnected, q, s.stops[i].distance,
                    "roadmap plan: the " + std::string(is_target ? "target " : "waypoint ") + fmt(q) +
                        " px lies in a vessel that is not connected to the one the tip " + fmt(tip_px) +
                        " px is in" + breakBetween(g, tip_comp, componentOf(g, s.stops[i])));
  }
}

}  // namespace

OnEdge nearestOn(const CentrelineGraph& g, const PointPx& q) {
  OnEdge best;
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const auto& pts = g.edges[e].points;
    double s = 0.0;
    for (size_t i = 0; i < pts.size(); ++i) {
      if (i > 0) s += (pts[i] - pts[i - 1]).norm();
      const double d = (pts[i] - q).norm();
      if (d < best.distance) best = OnEdge{static_cast<int>(e), i, pts[i], d, s};
    }
  }
  return best;
}

SnappedStops snapStops(const CentrelineGraph& g, const cv::Mat& mask, const PlannerParams& params,
                       const PointPx& tip_px, const PointPx& target_px, const std::vector<PointPx>& hints_px) {
  requireFinite(tip_px, target_px);
  SnappedStops s;
  s.tip = snapTip(g, params, tip_px);
  for (size_t i = 0; i < hints_px.size(); ++i) {
    if (!hints_px[i].allFinite()) throw RoadmapError("roadmap plan: waypoint " + std::to_string(i) + " is not finite");
    s.stops.push_back(snapStop(g, mask, params, hints_px[i], PlanError::Why::kHintNotInVessel,
                               "waypoint " + std::to_string(i)));
  }
  s.stops.push_back(snapStop(g, mask, params, target_px, PlanError::Why::kTargetNotInVessel, "the target"));
  requireConnected(g, s, tip_px, target_px, hints_px);
  return s;
}

}  // namespace endoservo::roadmap::internal
