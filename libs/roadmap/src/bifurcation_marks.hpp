#pragma once
// Where each passed bifurcation is marked on the finished route.
#include <vector>

#include "branch_side.hpp"
#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

/// Each bifurcation sits at the corner where the parent's centreline meets the branch's: the
/// skeleton's junction lies ahead of it in the widening (about a junction radius, the largest
/// disc inside the widening, beyond it), so the mark is that far before the route point
/// nearest to the junction, and a little more. Erring early is the safe side: the servo then
/// turns the J tip and gates its advance a little before the branches part. Marks that would
/// fall on the route's first or last point are left out.
std::vector<PlannedBifurcation> markBifurcations(const std::vector<PointPx>& route,
                                                 const std::vector<PassedJunction>& passed, const CentrelineGraph& g);

}  // namespace endoservo::roadmap::internal
