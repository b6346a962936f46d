#include "endoservo/roadmap/motion.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/LU>
#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>

namespace endoservo::roadmap {

double Motion::largestShiftPx(double w, double h) const {
  double m = 0;
  for (const PointPx& c : {PointPx(0, 0), PointPx(w, 0), PointPx(0, h), PointPx(w, h)})
    m = std::max(m, (toLive(c) - c).norm());
  return m;
}

void MotionParams::validate() const {
  auto bad = [](const std::string& w) { throw RoadmapError("motion estimator: " + w); };
  if (downsample < 1 || downsample > 16) bad("downsample must be 1..16");
  if (!(smoothing_px >= 0 && smoothing_px <= 20)) bad("smoothing_px must be 0..20");
  if (!(mask_dilate_px >= 0 && mask_dilate_px <= 200)) bad("mask_dilate_px must be 0..200");
  if (max_iterations < 1 || max_iterations > 1000) bad("max_iterations must be 1..1000");
  if (!(epsilon > 0 && epsilon < 1)) bad("epsilon must be in (0, 1)");
  if (!(max_shift_px > 0)) bad("max_shift_px must be > 0");
  if (!(max_scale_change > 0 && max_scale_change < 0.5)) bad("max_scale_change must be in (0, 0.5)");
  if (every_frames < 1) bad("every_frames must be >= 1");
}

MotionParams MotionParams::scaledBy(double factor) const {
  MotionParams p = *this;
  if (!(factor > 0) || !std::isfinite(factor)) throw RoadmapError("motion estimator: scale factor must be > 0");
  p.downsample = std::clamp(static_cast<int>(std::lround(downsample * factor)), 1, 16);
  p.mask_dilate_px = mask_dilate_px * factor;
  p.max_shift_px = max_shift_px * factor;
  return p;
}

MotionParams MotionParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"enabled", "downsample", "smoothing_px", "mask_dilate_px", "max_iterations", "epsilon",
                   "max_shift_px", "max_scale_change", "every_frames"});
  MotionParams p;
  p.enabled = s.get<bool>("enabled");
  p.downsample = s.getIntInRange("downsample", 1, 16);
  p.smoothing_px = s.getInRange("smoothing_px", 0, 20);
  p.mask_dilate_px = s.getInRange("mask_dilate_px", 0, 200);
  p.max_iterations = s.getIntInRange("max_iterations", 1, 1000);
  p.epsilon = s.getInRange("epsilon", 1e-8, 0.5);
  p.max_shift_px = s.getInRange("max_shift_px", 1, 10000);
  p.max_scale_change = s.getInRange("max_scale_change", 0.001, 0.45);
  p.every_frames = s.getIntInRange("every_frames", 1, 1000);
  p.validate();
  return p;
}

MotionEstimator::MotionEstimator(const MotionParams& params) : params_(params) { params_.validate(); }

namespace {
void toSmall(const cv::Mat& in, const MotionParams& p, cv::Mat& grey, cv::Mat& out) {
  if (in.channels() == 3) cv::cvtColor(in, grey, cv::COLOR_BGR2GRAY);
  else grey = in;
  cv::resize(grey, out, cv::Size(), 1.0 / p.downsample, 1.0 / p.downsample, cv::INTER_AREA);
  out.convertTo(out, CV_32F);
  if (p.smoothing_px > 0) cv::GaussianBlur(out, out, cv::Size(0, 0), p.smoothing_px);
}

/// W(u) = sc u + t, live -> roadmap, in the small images' corner coordinates.
struct Warp {
  double sc = 1.0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
};

/// The small roadmap, its gradients and the background mask (CV_8U, 255 = compared).
struct Reference {
  const cv::Mat& grey;
  const cv::Mat& gx;
  const cv::Mat& gy;
  const cv::Mat& mask;
};

/// The warp as cv::remap maps over a w x h image.
void warpMaps(const Warp& warp, int w, int h, cv::Mat& mapx, cv::Mat& mapy) {
  mapx.create(h, w, CV_32F);
  mapy.create(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    float* mx = mapx.ptr<float>(y);
    float* my = mapy.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      mx[x] = static_cast<float>(warp.sc * (x + 0.5) + warp.t.x() - 0.5);
      my[x] = static_cast<float>(warp.sc * (y + 0.5) + warp.t.y() - 0.5);
    }
  }
}

/// Gauss-Newton's normal equations in (sc, t) of roadmap(W(x)) - live(x) over the pixels the
/// warped mask keeps; `used` counts them.
struct NormalEquations {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  int used = 0;
};

NormalEquations normalEquations(const cv::Mat& rw, const cv::Mat& live, const cv::Mat& gxw, const cv::Mat& gyw,
                                const cv::Mat& mw) {
  NormalEquations ne;
  for (int y = 0; y < live.rows; ++y) {
    const float* r = rw.ptr<float>(y);
    const float* l = live.ptr<float>(y);
    const float* gx = gxw.ptr<float>(y);
    const float* gy = gyw.ptr<float>(y);
    const uint8_t* m = mw.ptr<uint8_t>(y);
    for (int x = 0; x < live.cols; ++x) {
      if (!m[x]) continue;
      const double e = r[x] - l[x];
      const Eigen::Vector3d j(gx[x] * (x + 0.5) + gy[x] * (y + 0.5), gx[x], gy[x]);
      ne.H += j * j.transpose();
      ne.g += j * e;
      ++ne.used;
    }
  }
  return ne;
}

/// Gauss-Newton on the masked background: roadmap(W(x)) ~ live(x), from `warp`, until a step
/// is below epsilon or max_iterations (the last step is used either way: each is small once
/// warm-started). Empty, or why it failed.
std::string refineWarp(const Reference& ref, const cv::Mat& live, const MotionParams& p, Warp& warp) {
  const int w = live.cols, h = live.rows;
  cv::Mat mapx, mapy, rw, gxw, gyw, mw;
  for (int it = 0; it < p.max_iterations; ++it) {
    warpMaps(warp, w, h, mapx, mapy);
    cv::remap(ref.grey, rw, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::remap(ref.gx, gxw, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::remap(ref.gy, gyw, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::remap(ref.mask, mw, mapx, mapy, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
    const NormalEquations ne = normalEquations(rw, live, gxw, gyw, mw);
    if (ne.used < w * h / 20) return "too little background to compare (" + std::to_string(ne.used) + " px)";
    const Eigen::Vector3d delta = -ne.H.ldlt().solve(ne.g);
    if (!delta.allFinite()) return "singular estimate";
    warp.sc += delta(0);
    warp.t += delta.tail<2>();
    if (std::abs(delta(0)) * w < p.epsilon && delta.tail<2>().norm() < p.epsilon) break;
  }
  return {};
}

}  // namespace

void MotionEstimator::setRoadmap(const cv::Mat& roadmap, const cv::Mat& vessel_mask) {
  if (roadmap.empty() || (roadmap.type() != CV_8UC1 && roadmap.type() != CV_8UC3))
    throw InvalidRoadmap("motion estimator: the roadmap must be a non-empty 8-bit grey or BGR image");
  if (!vessel_mask.empty() && (vessel_mask.size() != roadmap.size() || vessel_mask.type() != CV_8UC1))
    throw InvalidRoadmap("motion estimator: the vessel mask must be 8-bit and of the roadmap's size");
  toSmall(roadmap, params_, scratch_, reference_);
  roadmap_size_ = roadmap.size();
  cv::Sobel(reference_, ref_gx_, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(reference_, ref_gy_, CV_32F, 0, 1, 3, 0.125);
  cv::Mat keep(roadmap.size(), CV_8U, cv::Scalar(255));
  if (!vessel_mask.empty()) {
    cv::Mat grown;
    const int r = static_cast<int>(std::lround(params_.mask_dilate_px));
    if (r > 0)
      cv::dilate(vessel_mask, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    else
      grown = vessel_mask;
    keep.setTo(0, grown);
  }
  cv::resize(keep, mask_, reference_.size(), 0, 0, cv::INTER_AREA);
  mask_ = mask_ >= 250;
  // The image border: the warp reads outside it.
  const int b = std::max(2, reference_.cols / 32);
  mask_.rowRange(0, b).setTo(0);
  mask_.rowRange(mask_.rows - b, mask_.rows).setTo(0);
  mask_.colRange(0, b).setTo(0);
  mask_.colRange(mask_.cols - b, mask_.cols).setTo(0);
  motion_ = Motion{};
  frames_ = 0;
}

bool MotionEstimator::update(const cv::Mat& live, std::string* why) {
  auto fail = [&](const std::string& w) {
    ++failures_;
    if (why) *why = w;
    return false;
  };
  if (reference_.empty()) return fail("no roadmap");
  // The full sizes, not the downsampled ones: cv::resize rounds a size that the downsample does
  // not divide, so the small images' sizes do not tell frames of one size apart.
  if (live.empty() || live.size() != roadmap_size_)
    return fail("live frame " + std::to_string(live.cols) + "x" + std::to_string(live.rows) +
                " is not of the roadmap's size " + std::to_string(roadmap_size_.width) + "x" +
                std::to_string(roadmap_size_.height));
  if (frames_++ % params_.every_frames != 0) return true;
  toSmall(live, params_, scratch_, live_small_);
  // Warm-started from the last estimate (live -> roadmap in the small images).
  const double d = params_.downsample;
  Warp warp{1.0 / motion_.a(0, 0), -motion_.t_px / (motion_.a(0, 0) * d)};
  const std::string problem = refineWarp({reference_, ref_gx_, ref_gy_, mask_}, live_small_, params_, warp);
  if (!problem.empty()) return fail(problem);
  if (!(warp.sc > 0)) return fail("singular estimate");
  Motion m;
  m.a = Eigen::Matrix2d::Identity() / warp.sc;
  m.t_px = -d * warp.t / warp.sc;
  const double sx = m.a.col(0).norm(), sy = m.a.col(1).norm();
  if (std::abs(sx - 1) > params_.max_scale_change || std::abs(sy - 1) > params_.max_scale_change)
    return fail("implausible scale change");
  if (m.largestShiftPx(live.cols, live.rows) > params_.max_shift_px) return fail("implausible shift");
  motion_ = m;
  ++updates_;
  return true;
}

}  // namespace endoservo::roadmap
