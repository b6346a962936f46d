#pragma once
// The path the servo leads the tip along, in image pixels: the target alone, the operator's
// waypoints, or a vessel centreline from a vessel map. The last point is the target.
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "endoservo/core/error.hpp"

namespace endoservo::servo {

/// Root of this library's errors.
class ServoError : public core::Error {
 public:
  using core::Error::Error;
};

using PointPx = Eigen::Vector2d;

/// A bifurcation the route passes: where (arc length along the route) and to which side of the
/// direction of travel the chosen branch leaves (+1 right, -1 left, with the image's x right /
/// y down; "right" is the tangent turned by +90 degrees).
struct RouteBifurcation {
  RouteBifurcation() = default;
  RouteBifurcation(double at, int side_of_branch, std::vector<std::vector<PointPx>> other_branches = {})
      : at_px(at), side(side_of_branch), other_branches_px(std::move(other_branches)) {}

  double at_px = 0.0;
  int side = 0;
  /// The branches the route does not take there, as the roadmap shows them: each one's
  /// centreline from the junction out a few vessel widths (px); empty when not known.
  std::vector<std::vector<PointPx>> other_branches_px;
};

class Route {
 public:
  Route() = default;
  /// The target alone.
  static Route toTarget(const PointPx& target_px, double tolerance_px);
  /// Through `points_px` (waypoints or a centreline), the last one being the target; the
  /// bifurcations are kept in the order of their arc lengths. Throws
  /// ServoError on an empty list, a non-finite point or a tolerance <= 0.
  static Route through(std::vector<PointPx> points_px, double tolerance_px,
                       std::vector<RouteBifurcation> bifurcations = {});

  bool empty() const { return points_.empty(); }
  const PointPx& target() const { return points_.back(); }
  double tolerancePx() const { return tolerance_px_; }
  const std::vector<PointPx>& points() const { return points_; }
  const std::vector<RouteBifurcation>& bifurcations() const { return bifurcations_; }
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  /// The lumen's radius at the target, px, as the roadmap measured it (0: not known, e.g. a
  /// target given without a roadmap). A tip held beside the target within it is in the
  /// target's cross-section of the vessel.
  double targetLumenRadiusPx() const { return target_lumen_radius_px_; }
  /// Sets it (px, finite and >= 0; ServoError otherwise).
  void setTargetLumenRadiusPx(double radius_px);

  /// Point and unit tangent at arc length s (clamped).
  PointPx pointAt(double s) const;
  PointPx tangentAt(double s) const;
  /// Arc length of the route point nearest to p within [s_lo, s_hi], and its distance.
  double project(const PointPx& p, double s_lo, double s_hi, double* distance_px) const;
  /// Signed distance of p from the route at arc length s: > 0 on the right of travel.
  double lateralOffset(const PointPx& p, double s) const;

 private:
  std::vector<PointPx> points_;
  std::vector<double> s_;
  std::vector<RouteBifurcation> bifurcations_;
  double tolerance_px_ = 0.0;
  double target_lumen_radius_px_ = 0.0;
};

}  // namespace endoservo::servo
