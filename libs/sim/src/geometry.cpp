#include "endoservo/sim/geometry.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/sim/error.hpp"

namespace endoservo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Dense sampling of a curve before the arc-length resampling: fine enough that the chord
// error of the resampled polyline is far below a pixel at any rendering scale we use.
constexpr int kSubsamplesPerSpan = 64;

void checkPoints(const std::vector<Vec2>& pts, const char* what) {
  if (pts.size() < 2) throw SimError(std::string(what) + ": needs at least two points");
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!std::isfinite(pts[i].x()) || !std::isfinite(pts[i].y()))
      throw SimError(std::string(what) + ": point " + std::to_string(i) + " is not finite");
    if (i > 0 && (pts[i] - pts[i - 1]).norm() < 1e-9)
      throw SimError(std::string(what) + ": points " + std::to_string(i - 1) + " and " +
                     std::to_string(i) + " coincide");
  }
}

// Resamples a dense curve at a constant arc-length step.
std::vector<Vec2> resample(const std::vector<Vec2>& dense, double step_mm) {
  std::vector<Vec2> out;
  out.push_back(dense.front());
  double carried = 0.0;  // arc length since the last emitted point
  for (std::size_t i = 1; i < dense.size(); ++i) {
    Vec2 a = dense[i - 1];
    const Vec2 b = dense[i];
    double seg = (b - a).norm();
    while (carried + seg >= step_mm) {
      const double t = (step_mm - carried) / seg;
      a = a + t * (b - a);
      out.push_back(a);
      seg = (b - a).norm();
      carried = 0.0;
    }
    carried += seg;
  }
  if ((dense.back() - out.back()).norm() > 1e-6 * step_mm) out.push_back(dense.back());
  return out;
}

}  // namespace

Polyline Polyline::spline(const std::vector<Vec2>& cp, double step_mm) {
  checkPoints(cp, "spline");
  if (!(step_mm > 0.0)) throw SimError("spline: step must be > 0");
  std::vector<Vec2> dense;
  const std::size_t n = cp.size();
  for (std::size_t i = 0; i + 1 < n; ++i) {
    // Catmull-Rom with mirrored end points, so the curve passes through every control point
    // and starts/ends along the first/last chord.
    const Vec2 p1 = cp[i];
    const Vec2 p2 = cp[i + 1];
    const Vec2 p0 = i == 0 ? p1 - (p2 - p1) : cp[i - 1];
    const Vec2 p3 = i + 2 < n ? cp[i + 2] : p2 + (p2 - p1);
    for (int k = 0; k < kSubsamplesPerSpan; ++k) {
      const double t = static_cast<double>(k) / kSubsamplesPerSpan;
      const double t2 = t * t, t3 = t2 * t;
      dense.push_back(0.5 * ((2.0 * p1) + (-p0 + p2) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 +
                             (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t3));
    }
  }
  dense.push_back(cp.back());
  Polyline line;
  line.points_ = resample(dense, step_mm);
  line.finish();
  return line;
}

Polyline Polyline::straight(const std::vector<Vec2>& pts, double step_mm) {
  checkPoints(pts, "polyline");
  if (!(step_mm > 0.0)) throw SimError("polyline: step must be > 0");
  Polyline line;
  line.points_ = resample(pts, step_mm);
  line.finish();
  return line;
}

void Polyline::finish() {
  const std::size_t n = points_.size();
  s_.assign(n, 0.0);
  heading_.assign(n, 0.0);
  turning_.assign(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) s_[i] = s_[i - 1] + (points_[i] - points_[i - 1]).norm();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 d = i + 1 < n ? points_[i + 1] - points_[i] : points_[i] - points_[i - 1];
    double h = std::atan2(d.y(), d.x());
    if (i > 0) {  // unwrap so that differences are the true turning
      while (h - heading_[i - 1] > kPi) h -= 2 * kPi;
      while (h - heading_[i - 1] < -kPi) h += 2 * kPi;
      turning_[i] = turning_[i - 1] + std::abs(h - heading_[i - 1]);
    }
    heading_[i] = h;
  }
}

std::size_t Polyline::indexAt(double s, double* fraction) const {
  s = std::clamp(s, 0.0, length());
  auto it = std::upper_bound(s_.begin(), s_.end(), s);
  std::size_t i = it == s_.begin() ? 0 : static_cast<std::size_t>(it - s_.begin()) - 1;
  if (i + 1 >= s_.size()) i = s_.size() - 2;
  const double span = s_[i + 1] - s_[i];
  *fraction = span > 0 ? std::clamp((s - s_[i]) / span, 0.0, 1.0) : 0.0;
  return i;
}

Vec2 Polyline::pointAt(double s) const {
  double f;
  const std::size_t i = indexAt(s, &f);
  return points_[i] + f * (points_[i + 1] - points_[i]);
}

Vec2 Polyline::tangentAt(double s) const {
  double f;
  const std::size_t i = indexAt(s, &f);
  return (points_[i + 1] - points_[i]).normalized();
}

double Polyline::curvatureAt(double s, double window_mm) const {
  const double a = std::clamp(s - window_mm, 0.0, length());
  const double b = std::clamp(s + window_mm, 0.0, length());
  if (b - a < 1e-9) return 0.0;
  double fa, fb;
  const std::size_t ia = indexAt(a, &fa), ib = indexAt(b, &fb);
  const double ha = heading_[ia], hb = heading_[ib];
  // The heading array is unwrapped, so hb - ha is the turning between the two samples; its
  // sign in x-right/y-down coordinates is > 0 for a turn towards rightNormal().
  return (hb - ha) / (s_[ib] - s_[ia] > 1e-9 ? s_[ib] - s_[ia] : (b - a));
}

double Polyline::turningUpTo(double s) const {
  double f;
  const std::size_t i = indexAt(s, &f);
  return turning_[i] + f * (turning_[i + 1] - turning_[i]);
}

double Polyline::project(const Vec2& p, double* distance_mm) const {
  double best = 1e300, best_s = 0.0;
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
    const Vec2 d = points_[i + 1] - points_[i];
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - points_[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (points_[i] + t * d - p).norm();
    if (dist < best) {
      best = dist;
      best_s = s_[i] + t * (s_[i + 1] - s_[i]);
    }
  }
  if (distance_mm) *distance_mm = best;
  return best_s;
}

}  // namespace endoservo::sim
