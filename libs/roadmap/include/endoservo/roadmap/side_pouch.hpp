#pragma once
// Side pouches along a planned route: where the vessel mask of the roadmap reaches much farther
// to one side of the route than the lumen's radius, away from every junction of the centreline
// graph. On a contrast roadmap that is a side-wall aneurysm's neck and dome (a blob the
// vesselness fills and the skeleton prunes, so it is no branch of the graph: where the mask
// bulges, or where the pruned dead end left the route, CentrelineGraph::spurs), or a
// bifurcation of the route whose other branch is a dead end no longer than a dome (the
// skeleton kept the blob's branch). The haptic guidance resists pushing with the J tip towards
// one.
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap {

/// Section `servo_app.guidance.neck` of config/servo.yaml (no in-code defaults).
struct PouchParams {
  double ratio;              ///< the mask reaches this many times farther on one side than the other
  double min_excess_px;      ///< and at least this many px farther
  double max_reach_px;       ///< the mask is searched this far out from the route
  double junction_clear_px;  ///< route points this close to a junction (plus its radius) are branches, not pouches
  double min_run_px;         ///< a pouch spans at least this much of the route

  void validate() const;  ///< throws RoadmapError naming the bad value
  static PouchParams fromConfig(const core::ConfigNode& section);
};

/// A pouch beside the route.
struct SidePouch {
  double at_px = 0.0;              ///< arc length along the route where it reaches farthest
  int side = 0;                    ///< +1 right, -1 left of travel (x right, y down)
  PointPx where_px = PointPx::Zero();  ///< the route's point there
  double reach_px = 0.0;           ///< how far the mask reaches on its side
  /// Found as a bifurcation of the route whose other branch is a short dead end (the dome's
  /// blob kept a skeleton branch): that bifurcation is the neck, not a branch to avoid.
  bool at_junction = false;
};

/// The pouches beside `route` on `map` (its mask and junctions).
std::vector<SidePouch> findSidePouches(const VesselMap& map, const PlannedRoute& route, const PouchParams& params);

}  // namespace endoservo::roadmap
