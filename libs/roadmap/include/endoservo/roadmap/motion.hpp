#pragma once
// The anatomy's motion (breathing, patient shift) between the roadmap and a live frame,
// estimated on the background: Gauss-Newton image registration (least squares on the grey
// levels) of downsampled, smoothed images, with the vessels of the roadmap (where the
// roadmap's contrast and the live frame's wire differ) masked out. The model is a shift and
// an isotropic scale (what breathing does to a projection): p_live = A p_roadmap + t with
// A = a I. (OpenCV's ECC with a full affine model drifted on this mostly smooth background.)
#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/LU>
#include <opencv2/core.hpp>

#include "endoservo/core/config.hpp"
#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap {

/// Section `roadmap_motion` of config/servo.yaml; the in-code values are the shipped ones
/// (tests/config/test_shipped_config holds them equal).
struct MotionParams {
  bool enabled = true;
  int downsample = 8;          ///< the images are compared at 1/downsample of their size
  double smoothing_px = 1.0;   ///< Gaussian sigma at the compared size
  double mask_dilate_px = 24;  ///< roadmap vessels grown by this (full px) before masking
  int max_iterations = 20;
  double epsilon = 0.01;   ///< converged when a step moves the image by less (small px)
  double max_shift_px = 80.0;  ///< a larger estimate is a failure (kept previous)
  double max_scale_change = 0.05;
  int every_frames = 1;        ///< estimate on every n-th live frame

  void validate() const;
  /// For frames whose pixels are `factor` times the reference size (downsample and mask grow
  /// inversely, never below 1 and 0).
  MotionParams scaledBy(double factor) const;
  static MotionParams fromConfig(const core::ConfigNode& section);
};

/// p_live = A p_roadmap + t, full-size px (pixel-corner coordinates).
struct Motion {
  Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
  Eigen::Vector2d t_px = Eigen::Vector2d::Zero();
  PointPx toLive(const PointPx& roadmap_px) const { return a * roadmap_px + t_px; }
  PointPx toRoadmap(const PointPx& live_px) const { return a.inverse() * (live_px - t_px); }
  /// Largest displacement of a point of a w x h image, px.
  double largestShiftPx(double w, double h) const;
};

class MotionEstimator {
 public:
  explicit MotionEstimator(const MotionParams& params);
  /// A new roadmap and its vessel mask (full size, 255 = vessel; may be empty): the motion
  /// is reset to none.
  void setRoadmap(const cv::Mat& roadmap, const cv::Mat& vessel_mask);
  bool hasRoadmap() const { return !reference_.empty(); }
  /// Estimates the motion of `live` (same size as the roadmap; grey or BGR) relative to the
  /// roadmap, warm-started from the last estimate. Returns false (estimate unchanged, `why`
  /// set) when it did not converge or gave an implausible motion.
  bool update(const cv::Mat& live, std::string* why = nullptr);
  const Motion& motion() const { return motion_; }
  int failures() const { return failures_; }
  int updates() const { return updates_; }

 private:
  MotionParams params_;
  cv::Mat reference_;  ///< roadmap, downsampled, smoothed, CV_32F
  cv::Size roadmap_size_;  ///< the roadmap's own size, px: live frames must have it
  cv::Mat ref_gx_, ref_gy_;  ///< its gradients, grey per small px
  cv::Mat mask_;       ///< CV_8U, downsampled: 255 where the background is compared
  cv::Mat scratch_, live_small_;
  Motion motion_;
  int failures_ = 0;
  int updates_ = 0;
  int64_t frames_ = 0;
};

}  // namespace endoservo::roadmap
