#include "bifurcation_marks.hpp"

#include "polyline.hpp"

namespace endoservo::roadmap::internal {
namespace {

// A bifurcation is marked this much before the corner found: the servo gates its advance
// 12 px before the mark until the J tip points to the branch, and a late mark lets the tip
// reach the parting of the branches still pointing the wrong way (the corner's estimate
// scatters by about +-6 px).
constexpr double kBifurcationEarlyPx = 4.0;
// The junction lies this many junction radii beyond the corner.
constexpr double kCornerBeforeJunctionRadii = 1.25;

}  // namespace

std::vector<PlannedBifurcation> markBifurcations(const std::vector<PointPx>& route,
                                                 const std::vector<PassedJunction>& passed, const CentrelineGraph& g) {
  const std::vector<double> s = arcLengths(route);
  std::vector<PlannedBifurcation> marks;
  for (const PassedJunction& pj : passed) {
    const auto& node = g.nodes[static_cast<size_t>(pj.node)];
    const size_t near_i = nearestIndex(route, node.p);
    size_t i = near_i;
    while (i > 0 && s[i] > s[near_i] - kCornerBeforeJunctionRadii * node.radius_px - kBifurcationEarlyPx) --i;
    if (s[i] <= 0 || s[i] >= s.back()) continue;
    marks.push_back({s[i], route[i], pj.side, pj.others});
  }
  return marks;
}

}  // namespace endoservo::roadmap::internal
