#include "endoservo/servo/route.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace endoservo::servo {

Route Route::toTarget(const PointPx& target_px, double tolerance_px) {
  return through({target_px}, tolerance_px);
}

Route Route::through(std::vector<PointPx> points_px, double tolerance_px,
                     std::vector<RouteBifurcation> bifurcations) {
  if (points_px.empty()) throw ServoError("route: no points (need at least the target)");
  if (!(tolerance_px > 0) || !std::isfinite(tolerance_px))
    throw ServoError("route: tolerance " + std::to_string(tolerance_px) + " px must be > 0");
  Route r;
  for (size_t i = 0; i < points_px.size(); ++i) {
    const PointPx& p = points_px[i];
    if (!p.allFinite()) throw ServoError("route: point " + std::to_string(i) + " is not finite");
    // Repeated points would give a zero-length piece with no tangent.
    if (!r.points_.empty() && (p - r.points_.back()).norm() < 1e-9) continue;
    r.s_.push_back(r.points_.empty() ? 0.0 : r.s_.back() + (p - r.points_.back()).norm());
    r.points_.push_back(p);
  }
  for (const auto& b : bifurcations) {
    if (b.side != 1 && b.side != -1)
      throw ServoError("route: bifurcation side must be +1 (right) or -1 (left), got " +
                       std::to_string(b.side));
    if (!(b.at_px >= 0 && b.at_px <= r.length()))
      throw ServoError("route: bifurcation at " + std::to_string(b.at_px) +
                       " px is outside the route (length " + std::to_string(r.length()) + ")");
    for (const auto& branch : b.other_branches_px) {
      for (const PointPx& p : branch) {
        if (!p.allFinite())
          throw ServoError("route: a point of the other branch at the bifurcation at " + std::to_string(b.at_px) +
                           " px is not finite");
      }
    }
  }
  // In the order the tip meets them (the sweep looks for the next one ahead).
  std::stable_sort(bifurcations.begin(), bifurcations.end(),
                   [](const RouteBifurcation& a, const RouteBifurcation& b) { return a.at_px < b.at_px; });
  r.bifurcations_ = std::move(bifurcations);
  r.tolerance_px_ = tolerance_px;
  return r;
}

PointPx Route::pointAt(double s) const {
  if (points_.size() == 1 || s <= 0) return points_.front();
  if (s >= s_.back()) return points_.back();
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  const size_t i = static_cast<size_t>(it - s_.begin());  // s_[i-1] <= s < s_[i]
  const double f = (s - s_[i - 1]) / (s_[i] - s_[i - 1]);
  return points_[i - 1] + f * (points_[i] - points_[i - 1]);
}

PointPx Route::tangentAt(double s) const {
  if (points_.size() == 1) return PointPx(0, 0);
  const double sc = std::clamp(s, 0.0, s_.back());
  auto it = std::upper_bound(s_.begin(), s_.end(), sc);
  size_t i = static_cast<size_t>(it - s_.begin());
  i = std::clamp<size_t>(i, 1, points_.size() - 1);
  return (points_[i] - points_[i - 1]).normalized();
}

void Route::setTargetLumenRadiusPx(double radius_px) {
  if (!std::isfinite(radius_px) || radius_px < 0.0)
    throw ServoError("route: the lumen radius at the target must be finite and >= 0 px (got " +
                     std::to_string(radius_px) + ")");
  target_lumen_radius_px_ = radius_px;
}

double Route::project(const PointPx& p, double s_lo, double s_hi, double* distance_px) const {
  if (points_.size() == 1) {
    if (distance_px) *distance_px = (p - points_.front()).norm();
    return 0.0;
  }
  double best_s = std::clamp(s_lo, 0.0, s_.back());
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 1; i < points_.size(); ++i) {
    if (s_[i] < s_lo || s_[i - 1] > s_hi) continue;
    const PointPx a = points_[i - 1];
    const PointPx ab = points_[i] - a;
    const double f = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const double s = std::clamp(s_[i - 1] + f * (s_[i] - s_[i - 1]), s_lo, s_hi);
    const double d = (pointAt(s) - p).norm();
    if (d < best_d) {
      best_d = d;
      best_s = s;
    }
  }
  if (distance_px) *distance_px = std::isfinite(best_d) ? best_d : (pointAt(best_s) - p).norm();
  return best_s;
}

double Route::lateralOffset(const PointPx& p, double s) const {
  const PointPx t = tangentAt(s);
  const PointPx right(-t.y(), t.x());
  return (p - pointAt(s)).dot(right);
}

}  // namespace endoservo::servo
