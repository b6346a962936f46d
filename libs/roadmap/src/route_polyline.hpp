#pragma once
// The route along the skeleton: the legs from the tip through every stop joined end to end.
#include <cstddef>
#include <utility>
#include <vector>

#include "endoservo/roadmap/planner.hpp"
#include "snap.hpp"

namespace endoservo::roadmap::internal {

struct SkeletonRoute {
  std::vector<PointPx> points;                    ///< skeleton points, tip's first, target's last
  std::vector<std::pair<size_t, int>> junctions;  ///< (index in points, node id) of each node passed
};

/// The shortest legs from `tip` through `stops` in order; at least two points (the tip's and
/// the last stop's when the legs make fewer).
SkeletonRoute joinLegs(const CentrelineGraph& g, const OnEdge& tip, const std::vector<OnEdge>& stops);

}  // namespace endoservo::roadmap::internal
