#include "branch_side.hpp"

#include <algorithm>

#include "polyline.hpp"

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

std::optional<JunctionWays> junctionWays(const CentrelineGraph& g, int node, const std::vector<PointPx>& route,
                                         size_t at, double probe_px) {
  const auto& nd = g.nodes[static_cast<size_t>(node)];
  const PointPx j = nd.p;
  size_t back = at, fwd = at;
  while (back > 0 && (route[back] - j).norm() < probe_px) --back;
  while (fwd + 1 < route.size() && (route[fwd] - j).norm() < probe_px) ++fwd;
  if ((route[back] - j).norm() < 1e-6 || (route[fwd] - j).norm() < 1e-6) return std::nullopt;
  JunctionWays w;
  w.in = route[back];
  w.out = route[fwd];
  for (int ei : nd.edges) {
    const PointPx q = probeAlongEdge(g.edges[static_cast<size_t>(ei)], node, j, probe_px);
    // Skip the edges the route came in by and goes out by.
    if ((q - w.in).norm() < kSameWayFraction * probe_px || (q - w.out).norm() < kSameWayFraction * probe_px)
      continue;
    w.other_edges.push_back(ei);
  }
  return w;
}

std::optional<int> branchSide(const CentrelineGraph& g, int node, const std::vector<PointPx>& route, size_t at,
                              double probe_px) {
  const std::optional<JunctionWays> w = junctionWays(g, node, route, at, probe_px);
  if (!w) return std::nullopt;
  const PointPx j = g.nodes[static_cast<size_t>(node)].p;
  const PointPx t_in = (j - w->in).normalized();
  auto crossIn = [&](const PointPx& d) { return t_in.x() * d.y() - t_in.y() * d.x(); };
  std::vector<double> others;
  for (int ei : w->other_edges)
    others.push_back(crossIn(probeAlongEdge(g.edges[static_cast<size_t>(ei)], node, j, probe_px) - j));
  return sideAgainst(crossIn(w->out - j), others);
}

std::vector<std::vector<PointPx>> otherBranches(const CentrelineGraph& g, int node, const std::vector<PointPx>& route,
                                                size_t at, double probe_px) {
  std::vector<std::vector<PointPx>> out;
  const std::optional<JunctionWays> w = junctionWays(g, node, route, at, probe_px);
  if (!w) return out;
  const auto& nd = g.nodes[static_cast<size_t>(node)];
  for (int ei : w->other_edges) {
    std::vector<PointPx> pts = g.edges[static_cast<size_t>(ei)].points;
    if (g.edges[static_cast<size_t>(ei)].a != node) std::reverse(pts.begin(), pts.end());
    // From where the branch parts from the route (its centreline a junction radius away from
    // the route's: inside the junction's widening the two lumens are one) out to probe_px.
    std::vector<PointPx> stub;
    double length = 0.0;
    for (const PointPx& p : pts) {
      if (stub.empty()) {
        if ((route[nearestIndex(route, p)] - p).norm() >= nd.radius_px) stub.push_back(p);
        continue;
      }
      if (length >= probe_px) break;
      length += (p - stub.back()).norm();
      stub.push_back(p);
    }
    if (stub.size() >= 2) out.push_back(std::move(stub));
  }
  return out;
}

std::vector<PassedJunction> junctionsPassed(const CentrelineGraph& g, const SkeletonRoute& route, double probe_px) {
  std::vector<PassedJunction> passed;
  for (const auto& [at, n] : route.junctions) {
    if (g.nodes[static_cast<size_t>(n)].edges.size() < 3 || at == 0 || at + 1 >= route.points.size()) continue;
    if (const std::optional<int> side = branchSide(g, n, route.points, at, probe_px))
      passed.push_back({at, n, *side, otherBranches(g, n, route.points, at, probe_px)});
  }
  return passed;
}

}  // namespace endoservo::roadmap::internal
