#pragma once
// Re-centring at junctions. There the lumen widens into the other branches (and an aneurysm
// at the apex), so only the wall on the inside of the turn is plain: the centre is one radius
// in from it, along the wall's own normal (the image gradient), with the radius of the vessel
// that wall belongs to (the parent before the corner, the branch after it).
#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "branch_side.hpp"
#include "endoservo/roadmap/planner.hpp"
#include "walls.hpp"

namespace endoservo::roadmap::internal {

/// Route points with a centre of their own: between plain walls, or from a junction's inner wall.
struct Centring {
  std::vector<PointPx> centred;  ///< per path point; the path's point where not anchored
  std::vector<bool> anchored;
};

/// The path's points around each passed junction, from the junction's inner wall; later
/// junctions see the centres earlier ones set. `skeleton`: the route's skeleton points (the
/// passed junctions' indices are into it); `grey`: CV_32F, vessels dark; `step_px`: the path's spacing.
Centring recentreAtJunctions(const std::vector<PointPx>& path, const WallScan& walls,
                             const std::vector<PointPx>& skeleton, const std::vector<PassedJunction>& passed,
                             const CentrelineGraph& g, const cv::Mat& grey, double step_px);

}  // namespace endoservo::roadmap::internal
