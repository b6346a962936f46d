#include "route_smoothing.hpp"

#include <algorithm>

#include "polyline.hpp"
#include "running_median.hpp"

namespace endoservo::roadmap::internal {
namespace {

// Points that advance less than this fraction of a step along the path fall back.
constexpr double kMinAdvanceSteps = 0.25;
// The final running median spans 2 x this + 1 points.
constexpr size_t kRouteMedianHalfWindow = 3;

}  // namespace

std::vector<PointPx> interpolateCorrections(const std::vector<PointPx>& path, const Centring& c) {
  const size_t np = path.size();
  std::vector<PointPx> out = c.centred;
  auto good = [&](size_t k) { return static_cast<bool>(c.anchored[k]); };
  for (size_t i = 0; i < np; ++i) {
    if (good(i)) continue;
    size_t a = i, b = i;
    while (a > 0 && !good(a)) --a;
    while (b + 1 < np && !good(b)) ++b;
    if (good(a) && good(b) && b > a) {
      const double f = double(i - a) / double(b - a);
      out[i] = path[i] + (1 - f) * (out[a] - path[a]) + f * (out[b] - path[b]);
    } else if (good(a)) {
      out[i] = path[i] + (out[a] - path[a]);
    } else if (good(b)) {
      out[i] = path[i] + (out[b] - path[b]);
    }
  }
  return out;
}

std::vector<PointPx> keepAdvancing(const std::vector<PointPx>& path, const std::vector<PointPx>& centred,
                                   double step_px) {
  const size_t np = path.size();
  std::vector<PointPx> ordered{centred.front()};
  for (size_t i = 1; i < np; ++i) {
    const PointPx tdir = (path[std::min(np - 1, i + 1)] - path[i - 1]).normalized();
    const bool advances = (centred[i] - ordered.back()).dot(tdir) > kMinAdvanceSteps * step_px;
    if (advances || i + 1 == np) ordered.push_back(centred[i]);
  }
  return ordered;
}

std::vector<PointPx> finishRoute(const std::vector<PointPx>& points, double smoothing_px, double step_px) {
  const std::vector<PointPx> median = runningMedian(resample(points, step_px), kRouteMedianHalfWindow);
  return resample(smoothAlong(median, smoothing_px, step_px), step_px);
}

}  // namespace endoservo::roadmap::internal
