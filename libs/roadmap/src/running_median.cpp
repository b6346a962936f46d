#include "running_median.hpp"

#include <algorithm>

namespace endoservo::roadmap::internal {

double median(std::vector<double> v) {
  if (v.empty()) return -1.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::vector<PointPx> runningMedian(const std::vector<PointPx>& p, size_t half_window) {
  std::vector<PointPx> out = p;
  for (size_t i = half_window; i + half_window < p.size(); ++i) {
    std::vector<double> xs, ys;
    for (size_t k = i - half_window; k <= i + half_window; ++k) {
      xs.push_back(p[k].x());
      ys.push_back(p[k].y());
    }
    out[i] = PointPx(median(xs), median(ys));
  }
  return out;
}

std::vector<PointPx> runningMedianDirections(const std::vector<PointPx>& d, size_t half_window) {
  std::vector<PointPx> out = runningMedian(d, half_window);
  for (size_t i = half_window; i + half_window < out.size(); ++i) out[i].normalize();
  return out;
}

}  // namespace endoservo::roadmap::internal
