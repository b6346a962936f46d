#pragma once
// Medians that take out single wrong values (noise moves one wall point, not its neighbours).
#include <cstddef>
#include <vector>

#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

/// The element of rank size/2 (the middle one of an odd count, the upper middle of an even
/// one); -1 for an empty v (callers pass at least one value).
double median(std::vector<double> v);

/// Per coordinate, the median of each point and its `half_window` neighbours on either side;
/// the points with fewer neighbours on a side (the first and last `half_window`) are kept.
std::vector<PointPx> runningMedian(const std::vector<PointPx>& p, size_t half_window);

/// runningMedian of unit directions, each median made a unit direction again.
std::vector<PointPx> runningMedianDirections(const std::vector<PointPx>& d, size_t half_window);

}  // namespace endoservo::roadmap::internal
