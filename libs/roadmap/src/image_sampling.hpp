#pragma once
// Sub-pixel reading of CV_32F images.
#include <algorithm>

#include <opencv2/core.hpp>

namespace endoservo::roadmap::internal {

/// f (CV_32F) at (x, y) in pixel-corner coordinates (pixel (i, j) centred at i + 0.5, j + 0.5),
/// bilinear, clamped to the image.
inline double bilinear(const cv::Mat& f, double x, double y) {
  const double u = std::clamp(x - 0.5, 0.0, f.cols - 1.001), v = std::clamp(y - 0.5, 0.0, f.rows - 1.001);
  const int i = static_cast<int>(u), j = static_cast<int>(v);
  const double a = u - i, b = v - j;
  const float* r0 = f.ptr<float>(j);
  const float* r1 = f.ptr<float>(std::min(j + 1, f.rows - 1));
  const int i1 = std::min(i + 1, f.cols - 1);
  return (1 - b) * ((1 - a) * r0[i] + a * r0[i1]) + b * ((1 - a) * r1[i] + a * r1[i1]);
}

}  // namespace endoservo::roadmap::internal
