#include "vesselness.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace endoservo::roadmap::internal {
namespace {

// The vesselness is normalised by this percentile of its values, so that one bright spot does
// not set the scale.
constexpr double kHighPercentile = 0.995;

/// The Hessian's eigenvalues of `g` at every pixel (|e1| <= |e2|), scale-normalised for sigma
/// s, and the largest Hessian norm.
double hessianEigenvalues(const cv::Mat& g, double s, cv::Mat& l1, cv::Mat& l2) {
  cv::Mat dxx, dyy, dxy;
  cv::Sobel(g, dxx, CV_32F, 2, 0, 3, 0.25 * s * s);  // [1 -2 1] x [1 2 1]/4, scale-normalised
  cv::Sobel(g, dyy, CV_32F, 0, 2, 3, 0.25 * s * s);
  cv::Sobel(g, dxy, CV_32F, 1, 1, 3, 0.25 * s * s);
  double max_norm = 0.0;
  l1.create(g.size(), CV_32F);
  l2.create(g.size(), CV_32F);
  for (int y = 0; y < g.rows; ++y) {
    const float* a = dxx.ptr<float>(y);
    const float* d = dyy.ptr<float>(y);
    const float* b = dxy.ptr<float>(y);
    float* o1 = l1.ptr<float>(y);
    float* o2 = l2.ptr<float>(y);
    for (int x = 0; x < g.cols; ++x) {
      const double tr = 0.5 * (a[x] + d[x]);
      const double disc = std::sqrt(0.25 * (a[x] - d[x]) * (a[x] - d[x]) + b[x] * b[x]);
      double e1 = tr + disc, e2 = tr - disc;
      if (std::abs(e1) > std::abs(e2)) std::swap(e1, e2);
      o1[x] = static_cast<float>(e1);
      o2[x] = static_cast<float>(e2);
      max_norm = std::max(max_norm, std::hypot(e1, e2));
    }
  }
  return max_norm;
}

/// Parts of the mask smaller than `min_area` dropped, holes (4-connected, not touching the
/// border) smaller than `max_hole` filled (a hole would make a loop of the centreline).
cv::Mat dropPartsFillHoles(const cv::Mat& mask, double min_area, double max_hole) {
  cv::Mat labels, stats, cent;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, cent, 8);
  cv::Mat keep = cv::Mat::zeros(mask.size(), CV_8U);
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area) keep.setTo(255, labels == i);
  cv::Mat inv = 255 - keep;
  const int nh = cv::connectedComponentsWithStats(inv, labels, stats, cent, 4);
  for (int i = 1; i < nh; ++i) {
    const bool touches = stats.at<int>(i, cv::CC_STAT_LEFT) == 0 || stats.at<int>(i, cv::CC_STAT_TOP) == 0 ||
                         stats.at<int>(i, cv::CC_STAT_LEFT) + stats.at<int>(i, cv::CC_STAT_WIDTH) == inv.cols ||
                         stats.at<int>(i, cv::CC_STAT_TOP) + stats.at<int>(i, cv::CC_STAT_HEIGHT) == inv.rows;
    if (!touches && stats.at<int>(i, cv::CC_STAT_AREA) < max_hole) keep.setTo(255, labels == i);
  }
  return keep;
}

}  // namespace

cv::Mat frangi(const cv::Mat& img, const std::vector<double>& sigmas, double beta, double c_fraction) {
  cv::Mat best = cv::Mat::zeros(img.size(), CV_32F);
  cv::Mat g, l1, l2;
  for (double s : sigmas) {
    cv::GaussianBlur(img, g, cv::Size(0, 0), s);
    // Structure term c relative to this scale's largest Hessian norm (Frangi's suggestion).
    const double c = std::max(1e-6, c_fraction * hessianEigenvalues(g, s, l1, l2));
    for (int y = 0; y < img.rows; ++y) {
      const float* e1 = l1.ptr<float>(y);
      const float* e2 = l2.ptr<float>(y);
      float* out = best.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x) {
        if (e2[x] >= 0) continue;  // bright tube: strongly negative across it
        const double rb = e1[x] / e2[x];
        const double s2 = double(e1[x]) * e1[x] + double(e2[x]) * e2[x];
        const double v = std::exp(-rb * rb / (2 * beta * beta)) * (1 - std::exp(-s2 / (2 * c * c)));
        out[x] = std::max(out[x], static_cast<float>(v));
      }
    }
  }
  return best;
}

cv::Mat normalisedVesselness(const cv::Mat& grey, const PlannerParams& params) {
  // On the inverted image at the analysis size (vessels bright).
  const double ds = params.downsample;
  cv::Mat small;
  cv::resize(grey, small, cv::Size(), 1.0 / ds, 1.0 / ds, cv::INTER_AREA);
  small = 255.0 - small;
  std::vector<double> sigmas;
  for (double s : params.scales_px) sigmas.push_back(std::max(0.5, s / ds));
  const cv::Mat v = frangi(small, sigmas, params.frangi_beta, params.frangi_c_fraction);
  std::vector<float> vals(v.begin<float>(), v.end<float>());
  const size_t k = static_cast<size_t>(kHighPercentile * (vals.size() - 1));
  std::nth_element(vals.begin(), vals.begin() + static_cast<long>(k), vals.end());
  const double high = vals[k];
  if (!(high > 1e-6)) throw InvalidRoadmap("roadmap: no vessel-like structure in the image");
  return cv::min(v / high, 1.0);
}

cv::Mat vesselMask(const cv::Mat& vesselness, const PlannerParams& params) {
  cv::Mat mask = vesselness >= params.threshold_fraction;
  // Smooth the mask's outline (noise makes ragged edges, and ragged edges make skeleton spurs).
  const cv::Mat disk = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3));
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, disk);
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, disk);
  const double ds = params.downsample;
  mask = dropPartsFillHoles(mask, params.min_part_area_px / (ds * ds), params.max_hole_area_px / (ds * ds));
  if (cv::countNonZero(mask) == 0) throw InvalidRoadmap("roadmap: no vessel found (empty vessel mask)");
  return mask;
}

}  // namespace endoservo::roadmap::internal
