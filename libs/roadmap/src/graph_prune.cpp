#include "graph_prune.hpp"

#include <algorithm>
#include <vector>

#include "polyline.hpp"
#include "skeleton_graph.hpp"

namespace endoservo::roadmap::internal {
namespace {

// Two junctions joined by an edge shorter than this many times the sum of their lumen radii
// are one bifurcation: the skeleton of a junction's widening splits it into two a few px apart
// along a curved path.
constexpr double kJoinJunctionRadii = 1.5;

/// Marks the first spur (one at a time: its junction may become a pass-through) and every
/// loop of a node on itself (a hole in the mask), and removes them; whether any was.
bool dropOneSpurAndLoops(CentrelineGraph& g, double spur_max_px) {
  std::vector<bool> drop(g.edges.size(), false);
  bool changed = false;
  for (size_t i = 0; i < g.edges.size(); ++i) {
    const auto& e = g.edges[i];
    const auto& na = g.nodes[static_cast<size_t>(e.a)];
    const auto& nb = g.nodes[static_cast<size_t>(e.b)];
    const bool a_end = na.edges.size() == 1, b_end = nb.edges.size() == 1;
    if (a_end == b_end) continue;  // a whole piece, or between junctions
    const auto& junction = a_end ? nb : na;
    if (junction.edges.size() < 3) continue;
    // Measured beyond the junction's lumen: the skeleton of a wide vessel's bump, an aneurysm
    // dome or a blob on its wall reaches out of the junction by its radius before the bump's.
    if (e.length_px < spur_max_px + junction.radius_px) {
      g.spurs.push_back({junction.p, (a_end ? na : nb).p, e.length_px});
      drop[i] = true;
      changed = true;
      break;
    }
  }
  for (size_t i = 0; i < g.edges.size(); ++i)
    if (g.edges[i].a == g.edges[i].b) {
      drop[i] = true;
      changed = true;
    }
  if (!changed) return false;
  std::vector<CentrelineGraph::Edge> kept;
  for (size_t i = 0; i < g.edges.size(); ++i)
    if (!drop[i]) kept.push_back(std::move(g.edges[i]));
  g.edges = std::move(kept);
  rebuildAdjacency(g);
  return true;
}

/// The two edges of node n as one from ea's far end to eb's, or none when one of them loops.
bool mergedThrough(const CentrelineGraph& g, size_t n, CentrelineGraph::Edge& m) {
  const auto& nd = g.nodes[n];
  auto ea = g.edges[static_cast<size_t>(nd.edges[0])], eb = g.edges[static_cast<size_t>(nd.edges[1])];
  // Orient ea to end at n and eb to start at n.
  if (ea.b != static_cast<int>(n)) {
    std::reverse(ea.points.begin(), ea.points.end());
    std::swap(ea.a, ea.b);
  }
  if (eb.a != static_cast<int>(n)) {
    std::reverse(eb.points.begin(), eb.points.end());
    std::swap(eb.a, eb.b);
  }
  if (ea.a == static_cast<int>(n) || eb.b == static_cast<int>(n)) return false;
  m.a = ea.a;
  m.b = eb.b;
  m.points = ea.points;
  m.points.insert(m.points.end(), eb.points.begin() + 1, eb.points.end());
  m.length_px = polylineLength(m.points);
  return true;
}

/// Merges the first node of two edges away; whether there was one.
bool mergeOnePassThrough(CentrelineGraph& g) {
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    auto& nd = g.nodes[n];
    if (nd.edges.size() != 2) continue;
    const int e1 = nd.edges[0], e2 = nd.edges[1];
    CentrelineGraph::Edge m;
    if (e1 == e2 || !mergedThrough(g, n, m)) continue;
    std::vector<CentrelineGraph::Edge> kept;
    for (size_t i = 0; i < g.edges.size(); ++i)
      if (static_cast<int>(i) != e1 && static_cast<int>(i) != e2) kept.push_back(std::move(g.edges[i]));
    kept.push_back(std::move(m));
    g.edges = std::move(kept);
    nd.kind = CentrelineGraph::NodeKind::kEnd;  // no longer a junction; unused
    rebuildAdjacency(g);
    return true;
  }
  return false;
}

/// Junctions joined by a short edge are one bifurcation (a wide lumen at the junction, an
/// aneurysm at its apex): keeps the first such pair's node a, moved to their middle; whether
/// there was one.
bool joinOneCloseJunctionPair(CentrelineGraph& g) {
  for (size_t i = 0; i < g.edges.size(); ++i) {
    const auto e = g.edges[i];
    auto& na = g.nodes[static_cast<size_t>(e.a)];
    auto& nb = g.nodes[static_cast<size_t>(e.b)];
    if (na.edges.size() < 3 || nb.edges.size() < 3 || e.a == e.b) continue;
    if (e.length_px >= kJoinJunctionRadii * (na.radius_px + nb.radius_px)) continue;
    const PointPx mid = e.points[e.points.size() / 2];
    na.p = mid;
    na.radius_px = std::max(na.radius_px, nb.radius_px);
    for (auto& other : g.edges) {
      if (other.a == e.b) {
        other.a = e.a;
        other.points.front() = mid;
      }
      if (other.b == e.b) {
        other.b = e.a;
        other.points.back() = mid;
      }
      if (other.a == e.a) other.points.front() = mid;
      if (other.b == e.a) other.points.back() = mid;
    }
    g.edges.erase(g.edges.begin() + static_cast<long>(i));
    for (auto& other : g.edges) other.length_px = polylineLength(other.points);
    rebuildAdjacency(g);
    return true;
  }
  return false;
}

/// Each node's connected part (-1 for a node without edges).
std::vector<int> components(const CentrelineGraph& g) {
  std::vector<int> comp_of(g.nodes.size(), -1);
  int comp = 0;
  for (size_t s = 0; s < g.nodes.size(); ++s) {
    if (comp_of[s] >= 0 || g.nodes[s].edges.empty()) continue;
    std::vector<int> stack{static_cast<int>(s)};
    comp_of[s] = comp;
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      for (int ei : g.nodes[static_cast<size_t>(n)].edges) {
        const auto& e = g.edges[static_cast<size_t>(ei)];
        for (int o : {e.a, e.b})
          if (comp_of[static_cast<size_t>(o)] < 0) {
            comp_of[static_cast<size_t>(o)] = comp;
            stack.push_back(o);
          }
      }
    }
    ++comp;
  }
  return comp_of;
}

}  // namespace

void pruneGraph(CentrelineGraph& g, double spur_max_px) {
  for (bool changed = true; changed;) {
    changed = dropOneSpurAndLoops(g, spur_max_px);
    changed = mergeOnePassThrough(g) || changed;
    if (changed) continue;
    changed = joinOneCloseJunctionPair(g);
  }
  g.component = components(g);
  for (auto& n : g.nodes)
    n.kind = n.edges.size() >= 3 ? CentrelineGraph::NodeKind::kJunction : CentrelineGraph::NodeKind::kEnd;
}

}  // namespace endoservo::roadmap::internal
