#pragma once
// The online image Jacobian J (2x2, px/mm and px/deg: how the tip moves in the image for a push
// and a rotation). Probing first (a short push, then a short rotation, each measuring one
// column), then a Broyden rank-one update from every measured pair of (axis motion, tip
// motion), with the push column kept pointing along the route (alignment).
//
// The tip is measured in frames older than the control period, so the estimator keeps the
// axis positions of the last kAxisHistoryUs and pairs each tip with the axes at its frame's time.
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "endoservo/servo/route.hpp"
#include "endoservo/servo/servo_params.hpp"

namespace endoservo::servo {

/// A period of probing: the velocity it wants, what it is doing, and why it gave up if it did.
struct ProbeStep {
  Eigen::Vector2d wanted = Eigen::Vector2d::Zero();  ///< mm/s, deg/s
  std::string note;
  std::optional<std::string> failure;  ///< set when the last attempt saw no motion
};

class JacobianEstimator {
 public:
  /// Axis positions are kept this long (us): a frame's tip is paired with the axes at the
  /// frame's time, and frames reach the servo well within a second.
  static constexpr int64_t kAxisHistoryUs = 2'000'000;

  explicit JacobianEstimator(const JacobianParams& params) : params_(params) {}

  bool known() const { return known_; }
  const Eigen::Matrix2d& jacobian() const { return jacobian_; }
  /// Starts from a known Jacobian and skips probing.
  void set(const Eigen::Matrix2d& j);
  /// Forgets the estimate: probing starts again from its first axis.
  void reset();

  /// The axis positions of this control period.
  void recordAxes(int64_t utime, double push_mm, double rotation_deg);
  /// Not allowed to move, or blind: the next probe starts from its beginning, and the next tip
  /// starts a new Broyden pair.
  void pause();

  /// One period of probing. `new_tip`: tip_px (measured at tip_utime) was not seen before.
  ProbeStep probe(int64_t now_utime, bool new_tip, const PointPx& tip_px, int64_t tip_utime);
  /// Broyden: learns from a new tip measurement (after probing).
  void learn(const PointPx& tip_px, int64_t tip_utime, const PointPx& forward);
  /// Points the push column along `forward` (the route's direction at the tip, any length; zero:
  /// none) when it points more than kPushColumnMaxAngleDeg away from it.
  void alignPushColumn(const PointPx& forward);
  /// After a stall: a push column worn below half of the probed one (Broyden learnt "pushing
  /// does nothing" at the carina) is replaced by the probed one, aligned with `forward`.
  void restoreWornPushColumn(const PointPx& forward);

  /// The route's forward direction at arc length progress_px: the chord kForwardChordPx behind
  /// to ahead of it (zero on a route of one point).
  static PointPx forwardAt(const Route& route, double progress_px);

 private:
  struct AxisSample {
    int64_t utime;
    double push_mm;
    double rotation_deg;
  };
  bool axesAt(int64_t utime, Eigen::Vector2d* q) const;
  void broydenUpdate(const Eigen::Vector2d& dq, const Eigen::Vector2d& dp, const PointPx& forward);
  /// A probe over: takes its column, or counts a failed attempt.
  void finishProbe(ProbeStep& step);

  JacobianParams params_;
  Eigen::Matrix2d jacobian_ = Eigen::Matrix2d::Zero();
  bool known_ = false;
  Eigen::Vector2d probed_push_column_ = Eigen::Vector2d::Zero();  ///< px/mm, from probing

  std::deque<AxisSample> history_;
  // The start of the current Broyden pair.
  bool have_last_tip_ = false;
  PointPx last_tip_px_ = PointPx::Zero();
  Eigen::Vector2d last_tip_q_ = Eigen::Vector2d::Zero();

  // The probe under way.
  int probe_axis_ = 0;  ///< 0 push, 1 rotation
  int probe_attempt_ = 0;
  int64_t probe_start_utime_ = INT64_MIN;
  bool probe_have_start_ = false;
  PointPx probe_start_tip_ = PointPx::Zero();
  Eigen::Vector2d probe_start_q_ = Eigen::Vector2d::Zero();
  PointPx probe_end_tip_ = PointPx::Zero();
  Eigen::Vector2d probe_end_q_ = Eigen::Vector2d::Zero();
  bool probe_have_end_ = false;
};

}  // namespace endoservo::servo
