#include "endoservo/roadmap/side_pouch.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "polyline.hpp"

namespace endoservo::roadmap {

void PouchParams::validate() const {
  if (!(ratio > 1.0)) throw RoadmapError("guidance neck: ratio must be > 1, not " + std::to_string(ratio));
  if (!(min_excess_px >= 0 && max_reach_px > 0 && junction_clear_px >= 0 && min_run_px >= 0))
    throw RoadmapError("guidance neck: lengths must be >= 0 (max_reach_px > 0)");
}

PouchParams PouchParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"ratio", "min_excess_px", "max_reach_px", "junction_clear_px", "min_run_px"});
  PouchParams p{};
  p.ratio = s.getInRange("ratio", 1.01, 20);
  p.min_excess_px = s.getInRange("min_excess_px", 0, 500);
  p.max_reach_px = s.getInRange("max_reach_px", 1, 1000);
  p.junction_clear_px = s.getInRange("junction_clear_px", 0, 1000);
  p.min_run_px = s.getInRange("min_run_px", 0, 1000);
  return p;
}

namespace {

/// How far the mask reaches from p along the unit d, px (to max_px).
double reach(const cv::Mat& mask, const PointPx& p, const PointPx& d, double max_px) {
  for (double u = 1.0; u <= max_px; u += 1.0) {
    const PointPx q = p + u * d;
    const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y()));
    if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows || mask.at<uint8_t>(y, x) == 0) return u - 1.0;
  }
  return max_px;
}

/// Near a junction (a branch leaves) or an end (the mask is blob-like where a vessel ends or
/// leaves the view): no pouch is judged there. A node without edges is a blob's own skeleton
/// (a dome's), not a vessel's.
bool nearNode(const CentrelineGraph& g, const PointPx& p, double clear_px) {
  for (const auto& n : g.nodes)
    if (!n.edges.empty() && (n.p - p).norm() <= clear_px + n.radius_px) return true;
  return false;
}

struct Sample {
  double s = 0.0;
  int side = 0;  ///< the side the mask reaches far to, 0: none
  double reach_px = 0.0;
};

/// `arc`: the route's arc length at each of its points (internal::arcLengths).
std::vector<Sample> scan(const VesselMap& map, const PlannedRoute& route, const std::vector<double>& arc,
                         const PouchParams& p) {
  const auto& pts = route.points_px;
  std::vector<Sample> out(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const double s = arc[i];
    out[i].s = s;
    // The route's ends (the tip's place, the target) are judged no more than the graph's.
    if (s < p.junction_clear_px || s > arc.back() - p.junction_clear_px) continue;
    const PointPx t = (pts[std::min(i + 1, pts.size() - 1)] - pts[i > 0 ? i - 1 : 0]);
    if (t.norm() < 1e-9 || nearNode(map.graph(), pts[i], p.junction_clear_px)) continue;
    const PointPx right = PointPx(-t.y(), t.x()).normalized();
    const double r = reach(map.mask(), pts[i], right, p.max_reach_px);
    const double l = reach(map.mask(), pts[i], -right, p.max_reach_px);
    const double far = std::max(r, l), near = std::min(r, l);
    if (far >= p.ratio * std::max(near, 1.0) && far - near >= p.min_excess_px) {
      out[i].side = r > l ? +1 : -1;
      out[i].reach_px = far;
    }
  }
  return out;
}

/// The route's side of p at arc length s: +1 right, -1 left.
int sideOf(const std::vector<PointPx>& pts, const std::vector<double>& arc, double s, const PointPx& p) {
  size_t i = 1;
  while (i + 1 < pts.size() && arc[i] < s) ++i;
  const PointPx t = pts[i] - pts[i - 1];
  return (p - pts[i]).dot(PointPx(-t.y(), t.x())) > 0 ? +1 : -1;
}

/// A route bifurcation whose other branch is a short dead end (no longer than max_reach_px):
/// a dome whose blob the skeleton kept, not a vessel.
void junctionPouches(const VesselMap& map, const PlannedRoute& route, const std::vector<double>& arc,
                     const PouchParams& p, std::vector<SidePouch>& out) {
  const CentrelineGraph& g = map.graph();
  const auto& pts = route.points_px;
  if (pts.size() < 2) return;
  for (const PlannedBifurcation& b : route.bifurcations) {
    for (const auto& n : g.nodes) {
      if (n.kind != CentrelineGraph::NodeKind::kJunction || (n.p - b.where_px).norm() > 2.0 * n.radius_px + 2.0) continue;
      for (int e : n.edges) {
        const CentrelineGraph::Edge& edge = g.edges[static_cast<size_t>(e)];
        const CentrelineGraph::Node& far = g.nodes[static_cast<size_t>(&g.nodes[static_cast<size_t>(edge.a)] == &n ? edge.b : edge.a)];
        if (far.kind != CentrelineGraph::NodeKind::kEnd || edge.length_px > p.max_reach_px) continue;
        if ((far.p - route.target_px).norm() <= p.max_reach_px) continue;  // the route's own end
        out.push_back({b.at_px, sideOf(pts, arc, b.at_px, far.p), b.where_px, edge.length_px, true});
      }
    }
  }
}

/// A dead end pruned from a junction on the route (CentrelineGraph::spurs), reaching out no
/// farther than max_reach_px: a dome the skeleton saw as a short branch, beside the route.
void spurPouches(const VesselMap& map, const PlannedRoute& route, const std::vector<double>& arc,
                 const PouchParams& p, std::vector<SidePouch>& out) {
  const auto& pts = route.points_px;
  if (pts.size() < 2) return;
  for (const CentrelineGraph::Spur& spur : map.graph().spurs) {
    if (spur.length_px > p.max_reach_px || (spur.end_px - route.target_px).norm() <= p.max_reach_px) continue;
    // The route point nearest the spur's base: the spur left the route there.
    size_t nearest = 0;
    for (size_t i = 1; i < pts.size(); ++i)
      if ((pts[i] - spur.base_px).norm() < (pts[nearest] - spur.base_px).norm()) nearest = i;
    if ((pts[nearest] - spur.base_px).norm() > p.junction_clear_px) continue;  // off this route
    const int side = sideOf(pts, arc, arc[nearest], spur.end_px);
    bool known = false;  // the mask's scan found it already
    for (const SidePouch& o : out) known = known || (o.side == side && std::fabs(o.at_px - arc[nearest]) <= p.junction_clear_px);
    if (!known) out.push_back({arc[nearest], side, pts[nearest], spur.length_px, false});
  }
}

}  // namespace

std::vector<SidePouch> findSidePouches(const VesselMap& map, const PlannedRoute& route, const PouchParams& params) {
  params.validate();
  std::vector<SidePouch> out;
  const std::vector<double> arc = internal::arcLengths(route.points_px);
  const std::vector<Sample> samples = scan(map, route, arc, params);
  size_t i = 0;
  while (i < samples.size()) {
    if (samples[i].side == 0) {
      ++i;
      continue;
    }
    // A run of samples reaching far to the same side: one pouch, where it reaches farthest.
    size_t j = i, best = i;
    while (j < samples.size() && samples[j].side == samples[i].side) {
      if (samples[j].reach_px > samples[best].reach_px) best = j;
      ++j;
    }
    if (samples[j - 1].s - samples[i].s >= params.min_run_px)
      out.push_back({samples[best].s, samples[i].side, route.points_px[best], samples[best].reach_px, false});
    i = j;
  }
  junctionPouches(map, route, arc, params, out);
  spurPouches(map, route, arc, params, out);
  return out;
}

}  // namespace endoservo::roadmap
