#pragma once
// The lumen's walls across the route at full resolution: along the normal of the (smoothed)
// skeleton path, the steepest fall into the dark lumen on one side and the steepest rise out
// of it on the other. Where both walls are plain and about as strong the middle is the centre.
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

struct Wall {
  bool found = false;
  double u = 0.0;         ///< along the normal, px
  double strength = 0.0;  ///< |gradient| there, grey/px
  PointPx at = PointPx::Zero();
};

struct WallPair {
  Wall left, right;  ///< at negative and positive u
};

/// The walls across `at` along the unit `normal`, searched out to max(8, 2.2 radius) px and
/// not within 0.45 radius of `at` (a wire lying in the lumen has edges of its own). `grey`:
/// CV_32F, vessels dark.
WallPair wallsAcross(const cv::Mat& grey, const PointPx& at, const PointPx& normal, double radius_px);

/// The walls at every point of the path, and where they are plain the centre between them.
struct WallScan {
  std::vector<Wall> left, right;
  std::vector<bool> reliable;      ///< both walls found, about as strong, about a lumen apart
  std::vector<double> half_width;  ///< half the distance between the walls where both are found
  std::vector<PointPx> centred;    ///< the middle where reliable, else the path's point
};

/// `distance`: CV_32F distance to the nearest non-vessel pixel (the lumen radius, px).
WallScan scanWalls(const std::vector<PointPx>& path, const cv::Mat& grey, const cv::Mat& distance);

}  // namespace endoservo::roadmap::internal
