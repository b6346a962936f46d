#include "polyline.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::roadmap::internal {

std::vector<double> arcLengths(const std::vector<PointPx>& p) {
  std::vector<double> s(p.size(), 0.0);
  for (size_t i = 1; i < p.size(); ++i) s[i] = s[i - 1] + (p[i] - p[i - 1]).norm();
  return s;
}

double polylineLength(const std::vector<PointPx>& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

std::vector<PointPx> resample(const std::vector<PointPx>& p, double step_px) {
  if (p.size() < 2) return p;
  const std::vector<double> s = arcLengths(p);
  const double len = s.back();
  if (len < 1e-9) return {p.front()};
  const int n = std::max(1, static_cast<int>(std::ceil(len / step_px)));
  std::vector<PointPx> out;
  size_t j = 1;
  for (int k = 0; k <= n; ++k) {
    const double t = len * k / n;
    while (j + 1 < s.size() && s[j] < t) ++j;
    const double f = (t - s[j - 1]) / std::max(1e-12, s[j] - s[j - 1]);
    out.push_back(p[j - 1] + std::clamp(f, 0.0, 1.0) * (p[j] - p[j - 1]));
  }
  return out;
}

std::vector<PointPx> smoothAlong(const std::vector<PointPx>& p, double sigma_px, double step_px) {
  if (sigma_px <= 0 || p.size() < 3) return p;
  const int r = static_cast<int>(std::ceil(2.5 * sigma_px / step_px));
  std::vector<PointPx> out(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const int ri = std::min<int>(r, static_cast<int>(std::min(i, p.size() - 1 - i)));
    PointPx acc = PointPx::Zero();
    double wsum = 0;
    for (int k = -ri; k <= ri; ++k) {
      const double w = std::exp(-0.5 * (k * step_px) * (k * step_px) / (sigma_px * sigma_px));
      acc += w * p[static_cast<size_t>(static_cast<int>(i) + k)];
      wsum += w;
    }
    out[i] = acc / wsum;
  }
  return out;
}

size_t nearestIndex(const std::vector<PointPx>& p, const PointPx& q) {
  size_t best = 0;
  double best_d = kInf;
  for (size_t i = 0; i < p.size(); ++i)
    if ((p[i] - q).norm() < best_d) {
      best_d = (p[i] - q).norm();
      best = i;
    }
  return best;
}

}  // namespace endoservo::roadmap::internal
