#pragma once
// From the re-centred points to the route: corrections carried to the points without a centre
// of their own, points that fall back dropped, single wrong walls taken out, smoothing.
#include <vector>

#include "endoservo/roadmap/planner.hpp"
#include "junction_centring.hpp"

namespace endoservo::roadmap::internal {

/// Every point of the path moved by the correction (centre - path point) of the anchored
/// points beside it: interpolated between two, the one on a side where there is one.
std::vector<PointPx> interpolateCorrections(const std::vector<PointPx>& path, const Centring& c);

/// Centres taken from a wall follow the wall's shape and may fall back along the path at a
/// corner: the points that advance at least a quarter step along the path (and the last).
std::vector<PointPx> keepAdvancing(const std::vector<PointPx>& path, const std::vector<PointPx>& centred,
                                   double step_px);

/// Resampled every `step_px` px, a running median over 7 points (single wrong walls), smoothed
/// (sd `smoothing_px`) and resampled again.
std::vector<PointPx> finishRoute(const std::vector<PointPx>& points, double smoothing_px, double step_px);

}  // namespace endoservo::roadmap::internal
