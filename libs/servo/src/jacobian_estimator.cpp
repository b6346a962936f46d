#include "endoservo/servo/jacobian_estimator.hpp"

#include <cmath>
#include <sstream>

namespace endoservo::servo {

namespace {
// Probing: the axes take time to reach the probe speed and to stop again; this settle time
// after the move (us) lets the last frames of the move arrive.
constexpr int64_t kProbeSettleUs = 150'000;
// Probing: an axis that made less than this share of the planned probe move (speed x duration;
// the rest goes to its ramp up and down) did not move: the probe is repeated.
constexpr double kProbeLeastMoveShare = 0.5;
// The push column may point at most this far from the route's forward direction at the tip
// (deg): the lumen guides the tip, and a bend or the J tip's side turns its motion by a few
// tens of degrees, not more.
constexpr double kPushColumnMaxAngleDeg = 60.0;
// The route's forward direction at the tip is that of the chord this far (px) behind and ahead
// of it: a planned route steps from pixel to pixel, so one segment's direction is off by up to
// 45 deg; 10 px is half a lumen's width.
constexpr double kForwardChordPx = 10.0;

const char* axisName(int axis) { return axis == 0 ? "push-pull" : "rotation"; }
}  // namespace

void JacobianEstimator::set(const Eigen::Matrix2d& j) {
  if (!j.allFinite()) throw ServoError("setJacobian: not finite");
  jacobian_ = j;
  known_ = true;
}

void JacobianEstimator::reset() {
  known_ = false;
  jacobian_.setZero();
  probe_axis_ = 0;
  probe_attempt_ = 0;
  probe_start_utime_ = INT64_MIN;
  probe_have_start_ = probe_have_end_ = false;
}

void JacobianEstimator::recordAxes(int64_t utime, double push_mm, double rotation_deg) {
  history_.push_back({utime, push_mm, rotation_deg});
  while (history_.size() > 2 && history_.front().utime < utime - kAxisHistoryUs) history_.pop_front();
}

void JacobianEstimator::pause() {
  probe_start_utime_ = INT64_MIN;
  have_last_tip_ = false;
}

bool JacobianEstimator::axesAt(int64_t utime, Eigen::Vector2d* q) const {
  if (history_.empty()) return false;
  if (utime <= history_.front().utime) {
    *q = {history_.front().push_mm, history_.front().rotation_deg};
    return utime == history_.front().utime || history_.size() == 1;
  }
  for (size_t i = 1; i < history_.size(); ++i) {
    if (history_[i].utime >= utime) {
      const AxisSample& a = history_[i - 1];
      const AxisSample& b = history_[i];
      const double f = b.utime == a.utime ? 1.0
                                          : static_cast<double>(utime - a.utime) /
                                                static_cast<double>(b.utime - a.utime);
      *q = {a.push_mm + f * (b.push_mm - a.push_mm),
            a.rotation_deg + f * (b.rotation_deg - a.rotation_deg)};
      return true;
    }
  }
  *q = {history_.back().push_mm, history_.back().rotation_deg};
  return true;
}

ProbeStep JacobianEstimator::probe(int64_t now_utime, bool new_tip, const PointPx& tip_px, int64_t tip_utime) {
  ProbeStep step;
  if (probe_start_utime_ == INT64_MIN) {
    probe_start_utime_ = now_utime;
    probe_have_start_ = probe_have_end_ = false;
  }
  const int64_t elapsed = now_utime - probe_start_utime_;
  Eigen::Vector2d q;
  if (new_tip && axesAt(tip_utime, &q)) {
    if (!probe_have_start_ && tip_utime >= probe_start_utime_) {
      probe_have_start_ = true;
      probe_start_tip_ = tip_px;
      probe_start_q_ = q;
    } else if (probe_have_start_) {
      probe_have_end_ = true;
      probe_end_tip_ = tip_px;
      probe_end_q_ = q;
    }
  }
  if (elapsed < params_.probe.duration_us && probe_have_start_) {
    step.wanted[probe_axis_] = probe_axis_ == 0 ? params_.probe.push_mm_s : params_.probe.rotation_deg_s;
  }
  std::ostringstream note;
  note << "probing " << axisName(probe_axis_) << " (attempt " << probe_attempt_ + 1 << ")";
  step.note = note.str();
  if (elapsed >= params_.probe.duration_us + kProbeSettleUs && probe_have_end_) finishProbe(step);
  return step;
}

void JacobianEstimator::finishProbe(ProbeStep& step) {
  const double dq = probe_end_q_[probe_axis_] - probe_start_q_[probe_axis_];
  const PointPx dp = probe_end_tip_ - probe_start_tip_;
  const double planned_dq = (probe_axis_ == 0 ? params_.probe.push_mm_s : params_.probe.rotation_deg_s) *
                            static_cast<double>(params_.probe.duration_us) * 1e-6;
  const bool axis_moved = std::fabs(dq) >= kProbeLeastMoveShare * planned_dq;
  const bool tip_moved = dp.norm() >= params_.probe.min_motion_px;
  // Push must move the tip (or the servo is blind); a rotation that barely moves the tip is
  // normal on a straight piece, and Broyden refines that column later.
  if (axis_moved && (tip_moved || probe_axis_ == 1)) {
    jacobian_.col(probe_axis_) = dp / dq;
    probe_attempt_ = 0;
    if (probe_axis_ == 0) {
      probed_push_column_ = jacobian_.col(0);
      probe_axis_ = 1;
    } else {
      known_ = true;
      have_last_tip_ = true;
      last_tip_px_ = probe_end_tip_;
      last_tip_q_ = probe_end_q_;
      probe_axis_ = 0;
    }
  } else if (++probe_attempt_ >= params_.probe.max_attempts) {
    std::ostringstream os;
    os << "probing " << axisName(probe_axis_) << " failed after " << probe_attempt_
       << " attempts: axis moved " << dq << (probe_axis_ == 0 ? " mm" : " deg") << ", tip moved "
       << dp.norm() << " px";
    step.failure = os.str();
  }
  probe_start_utime_ = INT64_MIN;
}

void JacobianEstimator::learn(const PointPx& tip_px, int64_t tip_utime, const PointPx& forward) {
  Eigen::Vector2d q;
  if (!axesAt(tip_utime, &q)) return;
  if (!have_last_tip_) {
    have_last_tip_ = true;
    last_tip_px_ = tip_px;
    last_tip_q_ = q;
    return;
  }
  const Eigen::Vector2d dq = q - last_tip_q_;
  if (std::fabs(dq[0]) < params_.broyden.min_push_mm && std::fabs(dq[1]) < params_.broyden.min_rotation_deg)
    return;
  broydenUpdate(dq, tip_px - last_tip_px_, forward);
  last_tip_px_ = tip_px;
  last_tip_q_ = q;
}

void JacobianEstimator::broydenUpdate(const Eigen::Vector2d& dq, const Eigen::Vector2d& dp,
                                      const PointPx& forward) {
  const BroydenParams& b = params_.broyden;
  // Scale the axes so that a "unit" of push and of rotation weigh alike in the rank-one
  // correction (mm and deg differ by ~2 orders of magnitude).
  const Eigen::Vector2d w(1.0 / (b.push_unit_mm * b.push_unit_mm),
                          1.0 / (b.min_rotation_deg * b.min_rotation_deg));
  const Eigen::Vector2d dqw = dq.cwiseProduct(w);
  const Eigen::Vector2d residual = dp - jacobian_ * dq;
  Eigen::Matrix2d correction = residual * dqw.transpose() / dqw.dot(dq);
  Eigen::Matrix2d j = jacobian_ + b.rate * correction;
  // A column that grows past a physical bound came from a disturbance (breathing, a jump of
  // the tracker), not from the axes: clamp its length.
  const double bounds[2] = {b.max_push_column_px_mm, b.max_rotation_column_px_deg};
  for (int c = 0; c < 2; ++c) {
    const double n = j.col(c).norm();
    if (n > bounds[c]) j.col(c) *= bounds[c] / n;
  }
  if (!j.allFinite()) return;
  jacobian_ = j;
  alignPushColumn(forward);
}

void JacobianEstimator::alignPushColumn(const PointPx& forward) {
  // Pushed, the wire's tip goes along the vessel it is in: a push column that points more than
  // kPushColumnMaxAngleDeg away from the route's forward direction at the tip was learnt from
  // something else (the tip's motion from a turn of the J tip, a jump of the tracker, a wall).
  // Left so, the law pulls back where it should push. Keep its length, point it forward.
  const double n = jacobian_.col(0).norm();
  if (!(n > 0) || !(forward.norm() > 0)) return;
  const PointPx unit = forward.normalized();
  if (jacobian_.col(0).dot(unit) >= std::cos(kPushColumnMaxAngleDeg * M_PI / 180.0) * n) return;
  jacobian_.col(0) = n * unit;
}

void JacobianEstimator::restoreWornPushColumn(const PointPx& forward) {
  if (jacobian_.col(0).norm() >= 0.5 * probed_push_column_.norm()) return;
  jacobian_.col(0) = probed_push_column_;
  alignPushColumn(forward);  // the probe measured its length; its direction is the route's here
}

PointPx JacobianEstimator::forwardAt(const Route& route, double progress_px) {
  if (route.points().size() < 2) return PointPx::Zero();
  return route.pointAt(progress_px + kForwardChordPx) - route.pointAt(progress_px - kForwardChordPx);
}

}  // namespace endoservo::servo
