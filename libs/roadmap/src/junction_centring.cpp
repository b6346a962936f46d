#include "junction_centring.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "image_sampling.hpp"
#include "polyline.hpp"
#include "running_median.hpp"

namespace endoservo::roadmap::internal {
namespace {

// The zone is three junction radii each way (the widening at a junction reaches about as far
// as the branches' lumens overlap, and an apex aneurysm's neck a little farther), at least this.
constexpr double kMinZonePx = 20.0;
// The parent's and the branch's directions are taken over this length of plain points next
// to the zone (the branches curve farther on).
constexpr double kDirectionSpanPx = 24.0;
// Fewer plain points on a side, or wall points in the zone, leave the zone as it is.
constexpr size_t kMinPlainPoints = 3;
constexpr size_t kMinWallPoints = 5;
// Noise moves single wall points: a running median over 2 x this + 1 of them.
constexpr size_t kWallMedianHalfWindow = 2;

struct Zone {
  size_t centre = 0, first = 0, last = 0;  ///< path indices
  size_t span = 0;                         ///< points each way from the centre
};

/// Radius and direction of the parent (before the zone) and the branch (after it).
struct Sides {
  double r_before = 0.0, r_after = 0.0;
  PointPx n_before = PointPx::Zero(), n_after = PointPx::Zero();  ///< their normals
};

/// The inner wall's points through the zone and its normal (the image gradient) at each.
struct InnerWall {
  std::vector<size_t> index;
  std::vector<PointPx> at, normal;
};

Zone zoneAround(const std::vector<PointPx>& path, const PointPx& junction_on_route, double radius_px, double step_px) {
  Zone z;
  z.centre = nearestIndex(path, junction_on_route);
  z.span = static_cast<size_t>(std::ceil(std::max(3.0 * radius_px, kMinZonePx) / step_px));
  z.first = z.centre > z.span ? z.centre - z.span : 0;
  z.last = std::min(path.size() - 1, z.centre + z.span);
  return z;
}

std::optional<Sides> plainSides(const WallScan& walls, const std::vector<PointPx>& centred, const Zone& z,
                                double step_px) {
  const size_t np = centred.size();
  const size_t look = z.span;  // as many plain points as the zone has on a side
  std::vector<double> hb, ha;
  std::vector<PointPx> cb, ca;
  for (size_t k = z.first; k-- > 0 && hb.size() < look;)
    if (walls.reliable[k]) { hb.push_back(walls.half_width[k]); cb.push_back(centred[k]); }
  for (size_t k = z.last + 1; k < np && ha.size() < look; ++k)
    if (walls.reliable[k]) { ha.push_back(walls.half_width[k]); ca.push_back(centred[k]); }
  if (hb.size() < kMinPlainPoints || ha.size() < kMinPlainPoints) return std::nullopt;
  const size_t span = static_cast<size_t>(std::ceil(kDirectionSpanPx / step_px));
  const size_t nd = std::min<size_t>({cb.size(), ca.size(), span}) - 1;
  const PointPx t_before = (cb.front() - cb[nd]).normalized();  // towards the junction
  const PointPx t_after = (ca[nd] - ca.front()).normalized();   // away from it
  return Sides{median(hb), median(ha), PointPx(-t_before.y(), t_before.x()), PointPx(-t_after.y(), t_after.x())};
}

InnerWall innerWall(const WallScan& walls, const Zone& z, int side, const cv::Mat& gx, const cv::Mat& gy) {
  InnerWall w;
  for (size_t i = z.first; i <= z.last; ++i) {
    const Wall& wall = side > 0 ? walls.right[i] : walls.left[i];
    if (!wall.found) continue;
    const PointPx gdir(bilinear(gx, wall.at.x(), wall.at.y()), bilinear(gy, wall.at.x(), wall.at.y()));
    if (gdir.norm() < 1e-6) continue;
    w.index.push_back(i);
    w.at.push_back(wall.at);
    w.normal.push_back(gdir.normalized());
  }
  return w;
}

/// One radius in from each wall point. Whose wall: the parent's, the branch's or the corner
/// between; the radius goes from the parent's to the branch's as the wall's normal turns from
/// the one to the other.
void centreFromWall(const InnerWall& w, const Sides& s, size_t centre, Centring& c) {
  const double turn_all = std::acos(std::clamp(std::abs(s.n_before.dot(s.n_after)), 0.0, 1.0));
  for (size_t k = 0; k < w.index.size(); ++k) {
    const size_t i = w.index[k];
    const double turn_here = std::acos(std::clamp(std::abs(w.normal[k].dot(s.n_before)), 0.0, 1.0));
    const double f = turn_all > 1e-3 ? std::clamp(turn_here / turn_all, 0.0, 1.0) : (i < centre ? 0.0 : 1.0);
    const double r = (1 - f) * s.r_before + f * s.r_after;
    c.centred[i] = w.at[k] - r * w.normal[k];  // the lumen is dark: the gradient points out of it
    c.anchored[i] = true;
  }
}

}  // namespace

Centring recentreAtJunctions(const std::vector<PointPx>& path, const WallScan& walls,
                             const std::vector<PointPx>& skeleton, const std::vector<PassedJunction>& passed,
                             const CentrelineGraph& g, const cv::Mat& grey, double step_px) {
  Centring c{walls.centred, walls.reliable};
  if (passed.empty()) return c;
  cv::Mat gx, gy;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 0.125);
  for (const PassedJunction& pj : passed) {
    const Zone z = zoneAround(path, skeleton[pj.route_index], g.nodes[static_cast<size_t>(pj.node)].radius_px, step_px);
    const std::optional<Sides> sides = plainSides(walls, c.centred, z, step_px);
    if (!sides) continue;
    InnerWall w = innerWall(walls, z, pj.side, gx, gy);
    if (w.index.size() < kMinWallPoints) continue;
    w.at = runningMedian(w.at, kWallMedianHalfWindow);
    w.normal = runningMedianDirections(w.normal, kWallMedianHalfWindow);
    centreFromWall(w, *sides, z.centre, c);
  }
  return c;
}

}  // namespace endoservo::roadmap::internal
