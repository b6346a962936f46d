#pragma once
// Snapping the tip, the waypoint hints and the target onto the centreline graph, with the
// errors that say why a point cannot be used.
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/roadmap/planner.hpp"
#include "polyline.hpp"

namespace endoservo::roadmap::internal {

/// A point of the centreline graph: an edge and the nearest of its polyline's points.
struct OnEdge {
  int edge = -1;
  size_t index = 0;  ///< nearest point of the edge's polyline
  PointPx p = PointPx::Zero();
  double distance = kInf;
  double s = 0.0;    ///< arc length along the edge from node a
};

/// The graph's point nearest to q (edge -1 and infinite distance on an empty graph).
OnEdge nearestOn(const CentrelineGraph& g, const PointPx& q);

struct SnappedStops {
  OnEdge tip;
  std::vector<OnEdge> stops;  ///< the hints in order, the target last
};

/// The tip, hints and target on the graph. Throws RoadmapError for a point that is not finite
/// and PlanError for one too far from every centreline (a hint or target inside the vessel
/// mask is accepted) or in a vessel part the tip's part does not reach.
SnappedStops snapStops(const CentrelineGraph& g, const cv::Mat& mask, const PlannerParams& params,
                       const PointPx& tip_px, const PointPx& target_px, const std::vector<PointPx>& hints_px);

}  // namespace endoservo::roadmap::internal
