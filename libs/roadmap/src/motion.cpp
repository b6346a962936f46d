#include "endoservo/roadmap/motion.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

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
}  // namespace

void MotionEstimator::setRoadmap(const cv::Mat& roadmap, const cv::Mat& vessel_mask) {
  if (roadmap.empty() || (roadmap.type() != CV_8UC1 && roadmap.type() != CV_8UC3))
    throw InvalidRoadmap("motion estimator: the roadmap must be a non-empty 8-bit grey or BGR image");
  if (!vessel_mask.empty() && (vessel_mask.size() != roadmap.size() || vessel_mask.type() != CV_8UC1))
    throw InvalidRoadmap("motion estimator: the vessel mask must be 8-bit and of the roadmap's size");
  toSmall(roadmap, params_, scratch_, reference_);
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
  if (live.empty() || live.cols / params_.downsample != reference_.cols ||
      live.rows / params_.downsample != reference_.rows)
    return fail("live frame " + std::to_string(live.cols) + "x" + std::to_string(live.rows) +
                " is not of the roadmap's size");
  if (frames_++ % params_.every_frames != 0) return true;
  toSmall(live, params_, scratch_, live_small_);
  // ECC: template = live, input = roadmap (its mask follows the warp): finds W with
  // roadmap(W(x)) ~ live(x), W in pixel-index coordinates of the small images.
  const double d = params_.downsample;
  // Current estimate (live -> roadmap), full-size corner coordinates: p_r = B p_l + c.
  const Eigen::Matrix2d B = motion_.a.inverse();
  const Eigen::Vector2d c = -B * motion_.t_px;
  // Small corner coords u = p / d; index coords x = u - 0.5: x_r = B x_l + (c/d + 0.5 (B 1 - 1)).
  const Eigen::Vector2d one(1, 1);
  const Eigen::Vector2d c_idx = c / d + 0.5 * (B * one - one);
  cv::Mat w = (cv::Mat_<float>(2, 3) << B(0, 0), B(0, 1), c_idx.x(), B(1, 0), B(1, 1), c_idx.y());
  try {
    cv::findTransformECC(live_small_, reference_, w, cv::MOTION_AFFINE,
                         cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, params_.max_iterations,
                                          params_.epsilon),
                         mask_, 1);
  } catch (const cv::Exception& e) {
    return fail(std::string("ECC did not converge: ") + e.err);
  }
  Eigen::Matrix2d nb;
  nb << w.at<float>(0, 0), w.at<float>(0, 1), w.at<float>(1, 0), w.at<float>(1, 1);
  const Eigen::Vector2d nc_idx(w.at<float>(0, 2), w.at<float>(1, 2));
  const Eigen::Vector2d nc = d * (nc_idx - 0.5 * (nb * one - one));
  if (!nb.allFinite() || !nc.allFinite() || std::abs(nb.determinant()) < 1e-6) return fail("singular estimate");
  Motion m;
  m.a = nb.inverse();
  m.t_px = -m.a * nc;
  const double sx = m.a.col(0).norm(), sy = m.a.col(1).norm();
  if (std::abs(sx - 1) > params_.max_scale_change || std::abs(sy - 1) > params_.max_scale_change)
    return fail("implausible scale change");
  if (m.largestShiftPx(live.cols, live.rows) > params_.max_shift_px) return fail("implausible shift");
  motion_ = m;
  ++updates_;
  return true;
}

}  // namespace endoservo::roadmap
