#include "shortest_path.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>

namespace endoservo::roadmap::internal {
namespace {

/// Points of o's edge from o to node a (towards_a) or to node b.
std::vector<PointPx> edgePart(const CentrelineGraph& g, const OnEdge& o, bool towards_a) {
  const auto& pts = g.edges[static_cast<size_t>(o.edge)].points;
  std::vector<PointPx> out;
  if (towards_a) for (size_t i = o.index + 1; i-- > 0;) out.push_back(pts[i]);
  else for (size_t i = o.index; i < pts.size(); ++i) out.push_back(pts[i]);
  return out;
}

/// Points of the one edge `from` and `to` share, from `from` to `to`.
Leg legAlongOneEdge(const CentrelineGraph& g, const OnEdge& from, const OnEdge& to) {
  Leg leg;
  const auto& pts = g.edges[static_cast<size_t>(from.edge)].points;
  if (to.index >= from.index) for (size_t i = from.index; i <= to.index; ++i) leg.points.push_back(pts[i]);
  else for (size_t i = from.index + 1; i-- > to.index;) leg.points.push_back(pts[i]);
  return leg;
}

/// The nodes from a seed to `end_node`, in order.
std::vector<int> nodeChain(const NodeDistances& d, int end_node) {
  std::vector<int> chain{end_node};
  while (d.prev[static_cast<size_t>(chain.back())] >= 0) chain.push_back(d.prev[static_cast<size_t>(chain.back())]);
  std::reverse(chain.begin(), chain.end());
  return chain;
}

/// Out of `from`'s edge to the chain's first node, along the chain's edges, into `to`'s edge.
Leg legThroughNodes(const CentrelineGraph& g, const OnEdge& from, const OnEdge& to, const NodeDistances& d,
                    const std::vector<int>& chain) {
  const auto& ef = g.edges[static_cast<size_t>(from.edge)];
  const auto& et = g.edges[static_cast<size_t>(to.edge)];
  Leg leg;
  leg.points = edgePart(g, from, chain.front() == ef.a);
  leg.junctions.push_back({leg.points.size() - 1, chain.front()});
  for (size_t i = 1; i < chain.size(); ++i) {
    const auto& e = g.edges[static_cast<size_t>(d.via_edge[static_cast<size_t>(chain[i])])];
    std::vector<PointPx> pts = e.points;
    if (e.a != chain[i - 1]) std::reverse(pts.begin(), pts.end());
    leg.points.insert(leg.points.end(), pts.begin() + 1, pts.end());
    leg.junctions.push_back({leg.points.size() - 1, chain[i]});
  }
  std::vector<PointPx> last = edgePart(g, to, chain.back() == et.a);
  std::reverse(last.begin(), last.end());  // node -> to
  leg.points.insert(leg.points.end(), last.begin() + 1, last.end());
  return leg;
}

}  // namespace

NodeDistances shortestDistances(const CentrelineGraph& g, const std::vector<std::pair<int, double>>& seeds) {
  NodeDistances r{std::vector<double>(g.nodes.size(), kInf), std::vector<int>(g.nodes.size(), -1),
                  std::vector<int>(g.nodes.size(), -1)};
  using QueueEntry = std::pair<double, int>;
  std::priority_queue<QueueEntry, std::vector<QueueEntry>, std::greater<QueueEntry>> q;
  for (const auto& [n, d] : seeds)
    if (d < r.dist[static_cast<size_t>(n)]) {
      r.dist[static_cast<size_t>(n)] = d;
      q.push({d, n});
    }
  while (!q.empty()) {
    const auto [d, n] = q.top();
    q.pop();
    if (d > r.dist[static_cast<size_t>(n)]) continue;
    for (int ei : g.nodes[static_cast<size_t>(n)].edges) {
      const auto& e = g.edges[static_cast<size_t>(ei)];
      const int o = e.a == n ? e.b : e.a;
      const double nd = d + e.length_px;
      if (nd < r.dist[static_cast<size_t>(o)]) {
        r.dist[static_cast<size_t>(o)] = nd;
        r.via_edge[static_cast<size_t>(o)] = ei;
        r.prev[static_cast<size_t>(o)] = n;
        q.push({nd, o});
      }
    }
  }
  return r;
}

Leg shortestLeg(const CentrelineGraph& g, const OnEdge& from, const OnEdge& to) {
  const auto& ef = g.edges[static_cast<size_t>(from.edge)];
  const auto& et = g.edges[static_cast<size_t>(to.edge)];
  const double direct = from.edge == to.edge ? std::abs(to.s - from.s) : kInf;
  const NodeDistances d = shortestDistances(g, {{ef.a, from.s}, {ef.b, ef.length_px - from.s}});
  const double via_a = d.dist[static_cast<size_t>(et.a)] + to.s;
  const double via_b = d.dist[static_cast<size_t>(et.b)] + (et.length_px - to.s);
  if (direct <= std::min(via_a, via_b)) return legAlongOneEdge(g, from, to);
  return legThroughNodes(g, from, to, d, nodeChain(d, via_a <= via_b ? et.a : et.b));
}

}  // namespace endoservo::roadmap::internal
