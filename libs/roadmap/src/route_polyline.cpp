#include "route_polyline.hpp"

#include "shortest_path.hpp"

namespace endoservo::roadmap::internal {

SkeletonRoute joinLegs(const CentrelineGraph& g, const OnEdge& tip, const std::vector<OnEdge>& stops) {
  SkeletonRoute r;
  OnEdge from = tip;
  for (const OnEdge& s : stops) {
    const Leg leg = shortestLeg(g, from, s);
    // A leg starts where the one before ended: that point once.
    const size_t base = r.points.empty() ? 0 : r.points.size() - 1;
    if (!r.points.empty()) r.points.pop_back();
    for (const auto& [i, n] : leg.junctions) r.junctions.push_back({base + i, n});
    r.points.insert(r.points.end(), leg.points.begin(), leg.points.end());
    from = s;
  }
  if (r.points.size() < 2) r.points = {tip.p, stops.back().p};
  return r;
}

}  // namespace endoservo::roadmap::internal
