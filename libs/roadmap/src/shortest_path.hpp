#pragma once
// Shortest paths along the centreline graph: Dijkstra over its nodes, and the leg between two
// points on edges as a polyline of skeleton points.
#include <cstddef>
#include <utility>
#include <vector>

#include "endoservo/roadmap/planner.hpp"
#include "snap.hpp"

namespace endoservo::roadmap::internal {

/// Per node: the distance (px) from the nearest seed, the edge it was reached by and the node
/// before it (-1 for a seed or an unreached node; unreached nodes are infinitely far).
struct NodeDistances {
  std::vector<double> dist;
  std::vector<int> via_edge;
  std::vector<int> prev;
};

/// Dijkstra from the seeds (node, distance at which it starts) along the edges' lengths.
NodeDistances shortestDistances(const CentrelineGraph& g, const std::vector<std::pair<int, double>>& seeds);

/// A piece of the route between two stops.
struct Leg {
  std::vector<PointPx> points;                    ///< skeleton points from `from` to `to`
  std::vector<std::pair<size_t, int>> junctions;  ///< (index in points, node id) of each node passed
};

/// The shortest way along the graph from `from` to `to` (both on edges of one vessel part):
/// along their common edge, or out of `from`'s edge through the nodes and into `to`'s.
Leg shortestLeg(const CentrelineGraph& g, const OnEdge& from, const OnEdge& to);

}  // namespace endoservo::roadmap::internal
