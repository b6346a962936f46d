#pragma once
// From the roadmap image to the vessel mask: multi-scale Frangi vesselness, normalised by a
// high percentile, thresholded, its outline smoothed, small parts dropped and small holes filled.
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

/// Multi-scale Frangi vesselness of bright tubes in `img` (CV_32F), scales in its own px.
cv::Mat frangi(const cv::Mat& img, const std::vector<double>& sigmas, double beta, double c_fraction);

/// Vessels wider than the configured scales (largest `largest_sigma`, analysis px) cover, found
/// with wider scales, one step at a time: where a wider scale finds an elongated vessel that
/// the vesselness `v` (0..1, normalised) has none of (the lumen of a trunk whose walls alone
/// the configured scales see), its vesselness is added there. Stops at the first step that
/// finds none, so an image without wide vessels keeps `v` as it is.
void addWiderVessels(const cv::Mat& small, double largest_sigma, const PlannerParams& params, cv::Mat& v);

/// Vesselness 0..1 (CV_32F) of the dark vessels in `grey` (CV_32F, full size), at 1/downsample
/// of its size. Throws InvalidRoadmap when nothing in the image is vessel-like.
cv::Mat normalisedVesselness(const cv::Mat& grey, const PlannerParams& params);

/// Gaps between parts of `mask` (CV_8U, analysis size) joined where they are short (3 times
/// `largest_sigma`, analysis px) and the image `grey` (CV_32F, full size, vessels dark) is as
/// dark as a vessel all along them: the middle of a wide trunk's junction, which the vesselness
/// misses (blob-like), left the trunk and its branch apart. Parts apart over the background
/// stay apart.
void bridgeGaps(cv::Mat& mask, const cv::Mat& grey, double largest_sigma);

/// CV_8U 255 = vessel at the vesselness's size. Throws InvalidRoadmap when it is empty.
cv::Mat vesselMask(const cv::Mat& vesselness, const PlannerParams& params);

}  // namespace endoservo::roadmap::internal
