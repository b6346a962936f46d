#pragma once
// Polylines of image points: arc lengths, even resampling, smoothing along the arc length and
// the nearest point to a query.
#include <cstddef>
#include <limits>
#include <vector>

#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Arc length at every point from the first (px); empty for an empty polyline.
std::vector<double> arcLengths(const std::vector<PointPx>& p);
double polylineLength(const std::vector<PointPx>& p);

/// Points evenly spaced by at most `step_px` px along p, both ends kept.
std::vector<PointPx> resample(const std::vector<PointPx>& p, double step_px);

/// Gaussian smoothing (sd `sigma_px`) of an evenly spaced polyline (spacing `step_px`); the
/// window shrinks near the ends so that the end points stay where they are.
std::vector<PointPx> smoothAlong(const std::vector<PointPx>& p, double sigma_px, double step_px);

/// Index of the point of p nearest to q (the first of equals; 0 for an empty p).
size_t nearestIndex(const std::vector<PointPx>& p, const PointPx& q);

}  // namespace endoservo::roadmap::internal
