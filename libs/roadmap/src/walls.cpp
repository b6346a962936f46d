#include "walls.hpp"

#include <algorithm>
#include <cmath>

#include "image_sampling.hpp"

namespace endoservo::roadmap::internal {
namespace {

// The grey profile across the route is sampled every this many px.
constexpr double kProfileStepPx = 0.5;
// Both walls count as plain when the weaker is at least this fraction of the stronger and the
// lumen between them is this many times the radius at the point, at least and at most.
constexpr double kPlainStrengthRatio = 0.5;
constexpr double kPlainWidthMin = 0.6;
constexpr double kPlainWidthMax = 1.6;

}  // namespace

WallPair wallsAcross(const cv::Mat& grey, const PointPx& at, const PointPx& normal, double radius_px) {
  const double reach = std::max(8.0, 2.2 * radius_px);
  const double du = kProfileStepPx;
  const int nu = static_cast<int>(reach / du);
  std::vector<double> f(static_cast<size_t>(2 * nu + 1));
  for (int k = -nu; k <= nu; ++k) {
    const PointPx q = at + (k * du) * normal;
    f[static_cast<size_t>(k + nu)] = bilinear(grey, q.x(), q.y());
  }
  auto dd = [&](int j) { return (f[static_cast<size_t>(j + nu + 1)] - f[static_cast<size_t>(j + nu - 1)]) / (2 * du); };
  const int skip = static_cast<int>(0.45 * radius_px / du);
  double best_l = 0, best_r = 0;
  int kl = 0, kr = 0;
  for (int k = -nu + 1; k <= nu - 1; ++k) {
    const double d = dd(k);
    if (k <= -skip && d < best_l) { best_l = d; kl = k; }
    if (k >= skip && d > best_r) { best_r = d; kr = k; }
  }
  // The extreme to a fraction of a sample: the parabola through it and its neighbours.
  auto refine = [&](int k) {
    if (k <= -nu + 2 || k >= nu - 2) return double(k);
    const double y0 = dd(k - 1), y1 = dd(k), y2 = dd(k + 1);
    const double den = y0 - 2 * y1 + y2;
    return std::abs(den) > 1e-9 ? k + std::clamp(0.5 * (y0 - y2) / den, -0.5, 0.5) : double(k);
  };
  WallPair w;
  if (kl != 0) w.left = {true, refine(kl) * du, -best_l, at + refine(kl) * du * normal};
  if (kr != 0) w.right = {true, refine(kr) * du, best_r, at + refine(kr) * du * normal};
  return w;
}

WallScan scanWalls(const std::vector<PointPx>& path, const cv::Mat& grey, const cv::Mat& distance) {
  const size_t np = path.size();
  WallScan s{std::vector<Wall>(np), std::vector<Wall>(np), std::vector<bool>(np, false),
             std::vector<double>(np, 0.0), path};
  for (size_t i = 0; i < np; ++i) {
    const size_t a = i == 0 ? 0 : i - 1, b = std::min(np - 1, i + 1);
    PointPx t = path[b] - path[a];
    if (t.norm() < 1e-9) continue;
    t.normalize();
    const PointPx n(-t.y(), t.x());
    const double r = std::max(2.0, bilinear(distance, path[i].x(), path[i].y()));
    const WallPair w = wallsAcross(grey, path[i], n, r);
    s.left[i] = w.left;
    s.right[i] = w.right;
    if (!w.left.found || !w.right.found) continue;
    const double ratio = std::min(w.left.strength, w.right.strength) / std::max(w.left.strength, w.right.strength);
    s.half_width[i] = 0.5 * (w.right.u - w.left.u);
    if (ratio > kPlainStrengthRatio && s.half_width[i] > kPlainWidthMin * r && s.half_width[i] < kPlainWidthMax * r) {
      s.centred[i] = path[i] + (0.5 * (w.left.u + w.right.u)) * n;
      s.reliable[i] = true;
    }
  }
  return s;
}

}  // namespace endoservo::roadmap::internal
