#include "marker.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace endoservo::tracking::marker {

namespace {

// A marker pixel is beyond the ring's 2nd percentile by at least this many grey levels: the
// ring holds walls, shaft and noise, and the coil is darker than all of them.
constexpr double kRingPercentile = 0.02;
constexpr double kMarkerMarginGrey = 8.0;
// Fewer pixels than this is noise; more than this share of the box is not a compact marker.
constexpr int kMinMarkerPixels = 8;
constexpr double kMaxMarkerBoxShare = 0.5;
// The marker's centroid lies within this share of the box size from the box centre (the
// operator boxed the marker), and its spread within this share of the box's smaller side.
constexpr double kMaxCentroidOffsetShare = 0.3;
constexpr double kMaxSpreadShare = 0.4;
// Less contrast than this share of the init contrast is not the marker (it left the window,
// or the window holds noise only); so is less than this share of its pixel count.
constexpr double kMinContrastShare = 0.45;
constexpr double kMinPixelShare = 0.3;
// Centroid iterations (each re-centres the window), and the shift that ends them (px).
constexpr int kCentreIterations = 4;
constexpr double kCentreStopPx = 0.25;

double luminance(const ImageView& f, int x, int y) {
  const uint8_t* p = f.data + static_cast<size_t>(y) * f.stride_bytes;
  switch (f.format) {
    case PixelFormat::kGrey8:
      return p[x];
    case PixelFormat::kRgb8:
      p += 3 * x;
      return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    case PixelFormat::kBgr8:
      p += 3 * x;
      return 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];
    case PixelFormat::kRgba8:
      p += 4 * x;
      return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    case PixelFormat::kBgra8:
      p += 4 * x;
      return 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];
  }
  return 0.0;
}

struct Window {
  int x0, y0, x1, y1;  // [x0, x1) x [y0, y1), clipped
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  int area() const { return (x1 - x0) * (y1 - y0); }
};

Window windowAt(const ImageView& f, double x, double y, double hx, double hy) {
  Window w{static_cast<int>(std::floor(x - hx)), static_cast<int>(std::floor(y - hy)),
           static_cast<int>(std::ceil(x + hx)), static_cast<int>(std::ceil(y + hy))};
  w.x0 = std::clamp(w.x0, 0, f.width);
  w.x1 = std::clamp(w.x1, 0, f.width);
  w.y0 = std::clamp(w.y0, 0, f.height);
  w.y1 = std::clamp(w.y1, 0, f.height);
  return w;
}

/// "Darkness" of a pixel: its luminance, mirrored for a bright marker, so that the marker is
/// always the low end.
double level(const ImageView& f, bool dark, int x, int y) {
  const double v = luminance(f, x, y);
  return dark ? v : 255.0 - v;
}

/// Marker level now (mean of the darkest `k` levels) and the window's median.
void levels(std::vector<double>& values, int k, double& marker_level, double& median) {
  const size_t n = values.size();
  const size_t kk = std::clamp<size_t>(static_cast<size_t>(k), 1, std::max<size_t>(1, n / 4));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(n / 2), values.end());
  median = values[n / 2];
  std::nth_element(values.begin(), values.begin() + static_cast<long>(kk - 1), values.end());
  double sum = 0.0;
  for (size_t i = 0; i < kk; ++i) sum += values[i];
  marker_level = sum / static_cast<double>(kk);
}

}  // namespace

MarkerModel detect(const ImageView& f, const Box& box, double ring_margin) {
  MarkerModel best;
  const double hx = 0.5 * box.width, hy = 0.5 * box.height;
  const Window inner = windowAt(f, box.cx, box.cy, hx, hy);
  const Window outer = windowAt(f, box.cx, box.cy, hx * (1.0 + 2.0 * ring_margin),
                                hy * (1.0 + 2.0 * ring_margin));
  if (inner.empty() || outer.area() <= inner.area()) return best;
  for (const bool dark : {true, false}) {
    std::vector<double> ring;
    for (int y = outer.y0; y < outer.y1; ++y) {
      for (int x = outer.x0; x < outer.x1; ++x) {
        if (x >= inner.x0 && x < inner.x1 && y >= inner.y0 && y < inner.y1) continue;
        ring.push_back(level(f, dark, x, y));
      }
    }
    if (ring.empty()) continue;
    const size_t p = static_cast<size_t>(kRingPercentile * static_cast<double>(ring.size()));
    std::nth_element(ring.begin(), ring.begin() + static_cast<long>(p), ring.end());
    const double ring_low = ring[p];
    std::nth_element(ring.begin(), ring.begin() + static_cast<long>(ring.size() / 2), ring.end());
    const double ring_median = ring[ring.size() / 2];
    const double cut = ring_low - kMarkerMarginGrey;
    double n = 0, mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0, sum_level = 0;
    for (int y = inner.y0; y < inner.y1; ++y) {
      for (int x = inner.x0; x < inner.x1; ++x) {
        const double v = level(f, dark, x, y);
        if (v >= cut) continue;
        n += 1;
        sum_level += v;
        mx += x + 0.5;
        my += y + 0.5;
        sxx += (x + 0.5) * (x + 0.5);
        syy += (y + 0.5) * (y + 0.5);
        sxy += (x + 0.5) * (y + 0.5);
      }
    }
    if (n < kMinMarkerPixels || n > kMaxMarkerBoxShare * inner.area()) continue;
    mx /= n;
    my /= n;
    const double cxx = sxx / n - mx * mx, cyy = syy / n - my * my, cxy = sxy / n - mx * my;
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double l1 = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
    const double spread = std::sqrt(std::max(l1, 0.0));
    const double side = std::min(box.width, box.height);
    if (std::hypot(mx - box.cx, my - box.cy) > kMaxCentroidOffsetShare * side) continue;
    if (spread > kMaxSpreadShare * side) continue;
    const double marker_level = sum_level / n;
    const double contrast = ring_median - marker_level;
    if (contrast <= 2.0 * kMarkerMarginGrey) continue;
    if (best.present && contrast <= best.contrast) continue;
    best.present = true;
    best.dark = dark;
    best.pixel_count = static_cast<int>(n);
    best.contrast = contrast;
    // Halfway between the marker and the ring's darkest structures, as a share of the contrast.
    best.threshold_share = std::clamp((0.5 * (marker_level + ring_low) - marker_level) / contrast,
                                      0.15, 0.6);
    best.spread_px = spread;
    best.offset_x = box.cx - mx;
    best.offset_y = box.cy - my;
  }
  return best;
}

MarkerFix centre(const ImageView& f, const MarkerModel& m, double x, double y,
                 double radius_px) {
  MarkerFix fix;
  if (!m.present) return fix;
  std::vector<double> values;
  double cx = x, cy = y;
  for (int it = 0; it < kCentreIterations; ++it) {
    const Window w = windowAt(f, cx, cy, radius_px, radius_px);
    if (w.area() < 4 * kMinMarkerPixels) return fix;
    values.clear();
    for (int yy = w.y0; yy < w.y1; ++yy)
      for (int xx = w.x0; xx < w.x1; ++xx) values.push_back(level(f, m.dark, xx, yy));
    double marker_level = 0.0, median = 0.0;
    levels(values, m.pixel_count, marker_level, median);
    const double contrast = median - marker_level;
    if (contrast < kMinContrastShare * m.contrast) return fix;
    const double threshold = marker_level + m.threshold_share * contrast;
    double sw = 0, sx = 0, sy = 0;
    int count = 0;
    for (int yy = w.y0; yy < w.y1; ++yy) {
      for (int xx = w.x0; xx < w.x1; ++xx) {
        const double d = threshold - level(f, m.dark, xx, yy);
        if (d <= 0.0) continue;
        sw += d;
        sx += d * (xx + 0.5);
        sy += d * (yy + 0.5);
        ++count;
      }
    }
    if (count < kMinPixelShare * m.pixel_count || !(sw > 0.0)) return fix;
    const double nx = sx / sw, ny = sy / sw;
    const double shift = std::hypot(nx - cx, ny - cy);
    cx = nx;
    cy = ny;
    fix.found = true;
    fix.x = cx;
    fix.y = cy;
    fix.contrast = contrast;
    fix.pixels = count;
    fix.strength = std::min(1.0, contrast / m.contrast) *
                   std::min(1.0, static_cast<double>(count) / m.pixel_count);
    if (shift < kCentreStopPx) break;
  }
  return fix;
}

MarkerFix search(const ImageView& f, const MarkerModel& m, double x, double y,
                 double radius_px) {
  MarkerFix none;
  if (!m.present) return none;
  const Window w = windowAt(f, x, y, radius_px, radius_px);
  if (w.empty()) return none;
  // The darkest marker-sized patch: box sums of the level over a patch of the marker's size,
  // on a grid of half that size (the centring then finds the exact centroid).
  const int patch = std::max(3, static_cast<int>(std::lround(2.0 * m.spread_px)));
  const int step = std::max(1, patch / 2);
  double best_sum = 1e300;
  double bx = x, by = y;
  for (int py = w.y0; py + patch <= w.y1; py += step) {
    for (int px = w.x0; px + patch <= w.x1; px += step) {
      double s = 0.0;
      for (int yy = py; yy < py + patch; ++yy)
        for (int xx = px; xx < px + patch; ++xx) s += level(f, m.dark, xx, yy);
      if (s < best_sum) {
        best_sum = s;
        bx = px + 0.5 * patch;
        by = py + 0.5 * patch;
      }
    }
  }
  if (best_sum >= 1e300) return none;
  return centre(f, m, bx, by, std::max(2.0 * m.spread_px, 6.0));
}

}  // namespace endoservo::tracking::marker
