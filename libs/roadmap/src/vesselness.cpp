#include "vesselness.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <opencv2/imgproc.hpp>

namespace endoservo::roadmap::internal {
namespace {

// The vesselness is normalised by this percentile of its values, so that one bright spot does
// not set the scale.
constexpr double kHighPercentile = 0.995;
// Wider scales are tried in this geometric step beyond the largest configured one.
constexpr double kWiderScaleStep = 1.4;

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

namespace {

/// Normalised by the high percentile of its values; throws when nothing is vessel-like.
cv::Mat normalised(const cv::Mat& v) {
  std::vector<float> vals(v.begin<float>(), v.end<float>());
  const size_t k = static_cast<size_t>(kHighPercentile * (vals.size() - 1));
  std::nth_element(vals.begin(), vals.begin() + static_cast<long>(k), vals.end());
  const double high = vals[k];
  if (!(high > 1e-6)) throw InvalidRoadmap("roadmap: no vessel-like structure in the image");
  return cv::min(v / high, 1.0);
}

/// A part of a mask whose length is at least kMinElongation times its thickness (twice its
/// largest inner distance): a vessel, not a patch of the background's shading.
constexpr double kMinElongation = 4.0;
// Wider scales are tried at most this many steps beyond the largest configured one (x1.4^4 =
// 3.8 times it: a 10 px scale of the reference spacing then covers a 13 mm vessel).
constexpr int kMaxWiderSteps = 4;
// The ridge of a vesselness: at least this share of its high percentile.
constexpr double kRidgeShare = 0.5;

/// The elongated parts of `mask` of at least `min_area` px.
cv::Mat elongatedParts(const cv::Mat& mask, double min_area) {
  cv::Mat labels, stats, cent;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, cent, 8);
  cv::Mat dist;
  cv::distanceTransform(mask, dist, cv::DIST_L2, 3);
  std::vector<float> thickest(static_cast<size_t>(n), 0.f);
  for (int y = 0; y < mask.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const float* d = dist.ptr<float>(y);
    for (int x = 0; x < mask.cols; ++x) thickest[static_cast<size_t>(l[x])] = std::max(thickest[static_cast<size_t>(l[x])], d[x]);
  }
  cv::Mat keep = cv::Mat::zeros(mask.size(), CV_8U);
  for (int i = 1; i < n; ++i) {
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    const double thickness = 2.0 * std::max(1.0f, thickest[static_cast<size_t>(i)]);
    if (area >= min_area && area / (thickness * thickness) >= kMinElongation) keep.setTo(255, labels == i);
  }
  return keep;
}

}  // namespace

void addWiderVessels(const cv::Mat& small, double largest_sigma, const PlannerParams& params, cv::Mat& v) {
  const double ds = params.downsample;
  const double cap = std::min(50.0 / ds, std::min(small.cols, small.rows) / 8.0);
  double sigma = largest_sigma;
  for (int step = 0; step < kMaxWiderSteps; ++step) {
    sigma *= kWiderScaleStep;
    if (sigma > cap) return;
    const cv::Mat wide = normalised(frangi(small, {sigma}, params.frangi_beta, params.frangi_c_fraction));
    // Its ridge (the strong half of its vesselness) where the configured scales see no vessel:
    // around a thin vessel a wide scale's response peaks on that vessel, inside a trunk
    // whose walls alone were seen it peaks in the lumen between them.
    cv::Mat fresh = (wide >= kRidgeShare) & (v < params.threshold_fraction);
    fresh = elongatedParts(fresh, params.min_part_area_px / (ds * ds));
    if (cv::countNonZero(fresh) == 0) return;
    // The wider scale's vesselness where it found the fresh vessel (grown back over the walls
    // the configured scales saw), the configured scales' everywhere else.
    cv::Mat region;
    const int grow = static_cast<int>(std::ceil(2 * sigma));
    cv::dilate(fresh, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
    cv::Mat wide_there = cv::Mat::zeros(v.size(), CV_32F);
    wide.copyTo(wide_there, region);
    v = cv::max(v, wide_there);
  }
}

cv::Mat normalisedVesselness(const cv::Mat& grey, const PlannerParams& params) {
  // On the inverted image at the analysis size (vessels bright).
  const double ds = params.downsample;
  cv::Mat small;
  cv::resize(grey, small, cv::Size(), 1.0 / ds, 1.0 / ds, cv::INTER_AREA);
  small = 255.0 - small;
  std::vector<double> sigmas;
  for (double s : params.scales_px) sigmas.push_back(std::max(0.5, s / ds));
  cv::Mat v = normalised(frangi(small, sigmas, params.frangi_beta, params.frangi_c_fraction));
  if (params.wider_scales) addWiderVessels(small, *std::max_element(sigmas.begin(), sigmas.end()), params, v);
  return v;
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

namespace {

// A gap between two vessel parts is bridged when it is at most this many times the largest
// Hessian scale (analysis px) long: a junction of a wide trunk, whose blob-like middle the
// vesselness misses, leaves gaps of about one to two trunk radii.
constexpr double kBridgeMaxGapSigmas = 3.0;
// ...and when the image along it is as dark as a vessel: every sample at least this share of
// the way from the background's mean grey to the vessels' mean grey.
constexpr double kBridgeDarkShare = 0.5;

struct Part {
  std::vector<cv::Point> pixels;
};

/// The distances to part a of a mask and, per pixel, the label of the nearest pixel of a.
struct DistanceToPart {
  cv::Mat dist, nearest;
  std::vector<cv::Point> pixel_of_label;  ///< the pixel of a each label names
  DistanceToPart(const cv::Mat& labels, int a) {
    cv::distanceTransform(labels != a, dist, nearest, cv::DIST_L2, 5, cv::DIST_LABEL_PIXEL);
    for (int y = 0; y < labels.rows; ++y)
      for (int x = 0; x < labels.cols; ++x)
        if (labels.at<int>(y, x) == a) {
          const size_t l = static_cast<size_t>(nearest.at<int>(y, x));
          if (pixel_of_label.size() <= l) pixel_of_label.resize(l + 1);
          pixel_of_label[l] = cv::Point(x, y);
        }
  }
  /// The closest pixels of part a and part b: (a's, b's).
  std::pair<cv::Point, cv::Point> closest(const Part& b) const {
    float best = std::numeric_limits<float>::infinity();
    cv::Point q;
    for (const cv::Point& p : b.pixels)
      if (dist.at<float>(p) < best) {
        best = dist.at<float>(p);
        q = p;
      }
    return {pixel_of_label[static_cast<size_t>(nearest.at<int>(q))], q};
  }
};

}  // namespace

void bridgeGaps(cv::Mat& mask, const cv::Mat& grey, double largest_sigma) {
  cv::Mat labels;
  const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
  if (n <= 2) return;
  cv::Mat small;
  cv::resize(grey, small, mask.size(), 0, 0, cv::INTER_AREA);
  cv::Mat near_vessel;
  cv::dilate(mask, near_vessel, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
  const double vessel = cv::mean(small, mask)[0];
  const double background = cv::mean(small, ~near_vessel)[0];
  if (!(background > vessel)) return;
  const double dark_enough = background - kBridgeDarkShare * (background - vessel);
  std::vector<Part> parts(static_cast<size_t>(n));
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x)
      if (int l = labels.at<int>(y, x)) parts[static_cast<size_t>(l)].pixels.emplace_back(x, y);
  cv::Mat inside;
  cv::distanceTransform(mask, inside, cv::DIST_L2, 5);
  const double max_gap = kBridgeMaxGapSigmas * largest_sigma;
  for (int a = 1; a < n; ++a) {
    const DistanceToPart to_a(labels, a);
    for (int b = a + 1; b < n; ++b) {
      const auto [p, q] = to_a.closest(parts[static_cast<size_t>(b)]);
      if (cv::norm(p - q) > max_gap) continue;
      cv::LineIterator it(small, p, q, 8);
      bool dark = true;
      for (int i = 0; i < it.count && dark; ++i, ++it) dark = small.at<float>(it.pos()) <= dark_enough;
      if (!dark) continue;
      const double r = std::max(1.0, static_cast<double>(std::min(inside.at<float>(p), inside.at<float>(q))));
      cv::line(mask, p, q, cv::Scalar(255), static_cast<int>(std::lround(2 * r)));
    }
  }
}

}  // namespace endoservo::roadmap::internal
