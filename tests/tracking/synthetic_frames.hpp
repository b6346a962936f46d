#pragma once
// Small synthetic frames for the tracker tests: a target of a given grey level (or colour) on
// a noisy background, drawn with a seeded generator so every run sees the same pixels.
#include <opencv2/core.hpp>

#include <cstdint>
#include <random>

namespace endoservo::tracking::testing {

/// Background: uniform noise in [bg - noise, bg + noise]. Target: an axis-aligned ellipse (or
/// rectangle) of level `fg` +- noise, centre (cx, cy), size w x h (px).
inline cv::Mat drawGrey(int width, int height, double cx, double cy, double w, double h, int bg,
                        int fg, int noise, uint32_t seed, bool ellipse = true) {
  cv::Mat m(height, width, CV_8UC1);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> n(-noise, noise);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double dx = (x + 0.5 - cx) / (0.5 * w), dy = (y + 0.5 - cy) / (0.5 * h);
      const bool inside = ellipse ? dx * dx + dy * dy < 1.0 : (std::abs(dx) < 1 && std::abs(dy) < 1);
      const int v = (inside ? fg : bg) + n(rng);
      m.at<uint8_t>(y, x) = static_cast<uint8_t>(std::clamp(v, 0, 255));
    }
  }
  return m;
}

/// Colour version (BGR): background and target colours given as BGR.
inline cv::Mat drawBgr(int width, int height, double cx, double cy, double w, double h,
                       cv::Vec3b bg, cv::Vec3b fg, int noise, uint32_t seed) {
  cv::Mat m(height, width, CV_8UC3);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> n(-noise, noise);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double dx = (x + 0.5 - cx) / (0.5 * w), dy = (y + 0.5 - cy) / (0.5 * h);
      const cv::Vec3b c = dx * dx + dy * dy < 1.0 ? fg : bg;
      cv::Vec3b& px = m.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) px[k] = static_cast<uint8_t>(std::clamp(c[k] + n(rng), 0, 255));
    }
  }
  return m;
}

}  // namespace endoservo::tracking::testing
