#pragma once
// Plane geometry of the phantom, in millimetres, with the image's orientation: x right, y down.
// A Polyline is a centreline resampled at a fixed arc-length step so that position, tangent
// and curvature at any arc length are cheap lookups.
#include <Eigen/Core>

#include <vector>

namespace endoservo::sim {

using Vec2 = Eigen::Vector2d;

/// The normal used for "sides" everywhere in the simulator: the tangent turned by +90 deg in
/// x-right/y-down coordinates, i.e. the traveller's right-hand side as seen in the image.
inline Vec2 rightNormal(const Vec2& tangent) { return Vec2(-tangent.y(), tangent.x()); }
/// z of a x b: > 0 when b points to the right-hand side of a (see rightNormal).
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

class Polyline {
 public:
  Polyline() = default;
  /// A Catmull-Rom spline through `control_points` (at least two, no two consecutive equal),
  /// resampled every `step_mm` of arc length.
  static Polyline spline(const std::vector<Vec2>& control_points, double step_mm);
  /// Straight pieces between `points` (at least two), resampled every `step_mm`.
  static Polyline straight(const std::vector<Vec2>& points, double step_mm);

  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  /// Position at arc length s (clamped to [0, length]).
  Vec2 pointAt(double s) const;
  /// Unit tangent at s (direction of increasing arc length).
  Vec2 tangentAt(double s) const;
  /// Signed curvature at s, rad/mm, > 0 when turning towards rightNormal(); averaged over
  /// +-window_mm so that the resampling does not show.
  double curvatureAt(double s, double window_mm = 2.0) const;
  /// Integral of |curvature| ds from 0 to s, rad (the total turning of the path so far).
  double turningUpTo(double s) const;
  /// Arc length of the point of the polyline nearest to p, and that distance.
  double project(const Vec2& p, double* distance_mm = nullptr) const;

  const std::vector<Vec2>& points() const { return points_; }
  const std::vector<double>& arcLengths() const { return s_; }

 private:
  void finish();
  std::size_t indexAt(double s, double* fraction) const;
  std::vector<Vec2> points_;
  std::vector<double> s_;        ///< cumulative arc length per point
  std::vector<double> heading_;  ///< unwrapped tangent angle per point, rad
  std::vector<double> turning_;  ///< cumulative |d heading| per point, rad
};

}  // namespace endoservo::sim
