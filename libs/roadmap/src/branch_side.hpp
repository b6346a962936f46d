#pragma once
// Which side the route's branch leaves a junction on, judged against the junction's other
// branches.
#include <cstddef>
#include <optional>
#include <vector>

#include "endoservo/roadmap/planner.hpp"
#include "route_polyline.hpp"

namespace endoservo::roadmap::internal {

/// A bifurcation the route passes: where on the skeleton route, which node, the branch's side
/// (+1 right, -1 left of the direction of travel, "right" the tangent turned by +90 degrees
/// with x right and y down).
struct PassedJunction {
  size_t route_index = 0;
  int node = -1;
  int side = 0;
  /// The junction's other branches' centrelines, from where they part from the route out to
  /// the side probe (otherBranches).
  std::vector<std::vector<PointPx>> others;
};

/// How the route passes a junction: its points `probe_px` before and after it, and the
/// junction's edges that are neither of those ways (the branches not taken).
struct JunctionWays {
  PointPx in = PointPx::Zero();
  PointPx out = PointPx::Zero();
  std::vector<int> other_edges;
};

/// The ways at junction `node`, passed at `route[at]`; none when the route does not reach
/// `probe_px` away on one side.
std::optional<JunctionWays> junctionWays(const CentrelineGraph& g, int node, const std::vector<PointPx>& route,
                                         size_t at, double probe_px);

/// The side of the branch the route takes at junction `node`, passed at `route[at]`: the
/// cross product of the way in with the way out, `probe_px` from the junction, against those
/// of the junction's other edges (all below it: left, all above: right, else its own sign).
/// None when the route does not reach `probe_px` away on one side.
std::optional<int> branchSide(const CentrelineGraph& g, int node, const std::vector<PointPx>& route, size_t at,
                              double probe_px);

/// The centrelines of the branches the route does not take at junction `node` (passed at
/// `route[at]`), each from where it parts from the route (a junction radius away from it) out
/// `probe_px` along it; a branch that does not part from the route (a spur along its wall)
/// has none.
std::vector<std::vector<PointPx>> otherBranches(const CentrelineGraph& g, int node, const std::vector<PointPx>& route,
                                                size_t at, double probe_px);

/// Every junction of three or more edges the route passes strictly inside it, with its side.
std::vector<PassedJunction> junctionsPassed(const CentrelineGraph& g, const SkeletonRoute& route, double probe_px);

}  // namespace endoservo::roadmap::internal
