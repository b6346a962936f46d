#pragma once
// Cleaning the traced centreline graph: skeleton spurs and loops dropped, pass-through nodes
// merged away, junctions closer than their radii joined; then its connected parts.
#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

/// Removes end branches shorter than the limit (and than the junction's lumen radius times
/// 1.5: a skeleton spur into a wall's bump), merges the pieces of nodes left with two edges,
/// and joins junctions closer than their radii (one bifurcation seen as two); then labels the
/// connected parts and sets each node's kind from its degree.
void pruneGraph(CentrelineGraph& g, double spur_max_px);

}  // namespace endoservo::roadmap::internal
