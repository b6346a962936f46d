#pragma once
// From the roadmap image to the vessel mask: multi-scale Frangi vesselness, normalised by a
// high percentile, thresholded, its outline smoothed, small parts dropped and small holes filled.
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

/// Multi-scale Frangi vesselness of bright tubes in `img` (CV_32F), scales in its own px.
cv::Mat frangi(const cv::Mat& img, const std::vector<double>& sigmas, double beta, double c_fraction);

/// Vesselness 0..1 (CV_32F) of the dark vessels in `grey` (CV_32F, full size), at 1/downsample
/// of its size. Throws InvalidRoadmap when nothing in the image is vessel-like.
cv::Mat normalisedVesselness(const cv::Mat& grey, const PlannerParams& params);

/// CV_8U 255 = vessel at the vesselness's size. Throws InvalidRoadmap when it is empty.
cv::Mat vesselMask(const cv::Mat& vesselness, const PlannerParams& params);

}  // namespace endoservo::roadmap::internal
