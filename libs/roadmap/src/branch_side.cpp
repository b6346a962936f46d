#include "branch_side.hpp"

#include <algorithm>

namespace endoservo::roadmap::internal {
namespace {

// An edge whose probe point lies this fraction of the probe distance from the route's way in
// or out is that way, not another branch.
constexpr double kSameWayFraction = 0.35;

/// The first point of e's polyline, from `node`'s end, at least `probe_px` from j (or its far end).
PointPx probeAlongEdge(const CentrelineGraph::Edge& e, int node, const PointPx& j, double probe_px) {
  std::vector<PointPx> pts = e.points;
  if (e.a != node) std::reverse(pts.begin(), pts.end());
  size_t k = 0;
  while (k + 1 < pts.size() && (pts[k] - j).norm() < probe_px) ++k;
  return pts[k];
}

int sideAgainst(double chosen, const std::vector<double>& others) {
  if (!others.empty() && std::all_of(others.begin(), others.end(), [&](double o) { return chosen > o; })) return 1;
  if (!others.empty() && std::all_of(others.begin(), others.end(), [&](double o) { return chosen < o; })) return -1;
  return chosen >= 0 ? 1 : -1;
}

}  // namespace

std::optional<int> branchSide(const CentrelineGraph& g, int node, const std::vector<PointPx>& route, size_t at,
                              double probe_px) {
  const auto& nd = g.nodes[static_cast<size_t>(node)];
  const PointPx j = nd.p;
  size_t back = at, fwd = at;
  while (back > 0 && (route[back] - j).norm() < probe_px) --back;
  while (fwd + 1 < route.size() && (route[fwd] - j).norm() < probe_px) ++fwd;
  if ((route[back] - j).norm() < 1e-6 || (route[fwd] - j).norm() < 1e-6) return std::nullopt;
  const PointPx t_in = (j - route[back]).normalized();
  auto crossIn = [&](const PointPx& d) { return t_in.x() * d.y() - t_in.y() * d.x(); };
  std::vector<double> others;
  for (int ei : nd.edges) {
    const PointPx q = probeAlongEdge(g.edges[static_cast<size_t>(ei)], node, j, probe_px);
    // Skip the edges the route came in by and goes out by.
    if ((q - route[back]).norm() < kSameWayFraction * probe_px || (q - route[fwd]).norm() < kSameWayFraction * probe_px)
      continue;
    others.push_back(crossIn(q - j));
  }
  return sideAgainst(crossIn(route[fwd] - j), others);
}

std::vector<PassedJunction> junctionsPassed(const CentrelineGraph& g, const SkeletonRoute& route, double probe_px) {
  std::vector<PassedJunction> passed;
  for (const auto& [at, n] : route.junctions) {
    if (g.nodes[static_cast<size_t>(n)].edges.size() < 3 || at == 0 || at + 1 >= route.points.size()) continue;
    if (const std::optional<int> side = branchSide(g, n, route.points, at, probe_px))
      passed.push_back({at, n, *side});
  }
  return passed;
}

}  // namespace endoservo::roadmap::internal
