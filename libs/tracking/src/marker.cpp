#include "marker.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "pixel_levels.hpp"

namespace endoservo::tracking::marker {

namespace {

using levels::level;
using levels::Window;
using levels::windowAt;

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
// The wide search prefers patches near where it was asked to look: a patch at the full
// search radius must be darker by this share of the marker's contrast to win (a dark clip or
// a bone edge farther away is not the tip that moved a little).
constexpr double kSearchDistancePenalty = 0.5;

/// Marker level now (mean of the darkest `k` levels) and the window's median.
void darkestAndMedian(std::vector<double>& values, int k, double& marker_level, double& median) {
  const size_t n = values.size();
  const size_t kk = std::clamp<size_t>(static_cast<size_t>(k), 1, std::max<size_t>(1, n / 4));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(n / 2), values.end());
  median = values[n / 2];
  std::nth_element(values.begin(), values.begin() + static_cast<long>(kk - 1), values.end());
  double sum = 0.0;
  for (size_t i = 0; i < kk; ++i) sum += values[i];
  marker_level = sum / static_cast<double>(kk);
}

/// Level averaged over the 3x3 neighbourhood (clipped): quantum noise makes single dark
/// pixels everywhere at low dose; a marker is several pixels wide and survives the mean.
double smoothLevel(const ImageView& f, bool dark, int x, int y) {
  double s = 0.0;
  int n = 0;
  for (int j = std::max(0, y - 1); j <= std::min(f.height - 1, y + 1); ++j)
    for (int i = std::max(0, x - 1); i <= std::min(f.width - 1, x + 1); ++i) {
      s += level(f, dark, i, j);
      ++n;
    }
  return s / n;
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
        ring.push_back(smoothLevel(f, dark, x, y));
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
        const double v = smoothLevel(f, dark, x, y);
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
  // Reused between calls (the tracker calls this a few times a frame): no allocation once grown.
  thread_local std::vector<double> window_levels, sorted;
  double cx = x, cy = y;
  for (int it = 0; it < kCentreIterations; ++it) {
    const Window w = windowAt(f, cx, cy, radius_px, radius_px);
    if (w.area() < 4 * kMinMarkerPixels) return fix;
    window_levels.clear();
    for (int yy = w.y0; yy < w.y1; ++yy) {
      if (f.format == PixelFormat::kGrey8 && m.dark) {
        const uint8_t* row = f.data + static_cast<size_t>(yy) * f.stride_bytes;
        for (int xx = w.x0; xx < w.x1; ++xx) window_levels.push_back(row[xx]);
      } else {
        for (int xx = w.x0; xx < w.x1; ++xx) window_levels.push_back(level(f, m.dark, xx, yy));
      }
    }
    sorted = window_levels;
    double marker_level = 0.0, median = 0.0;
    darkestAndMedian(sorted, m.pixel_count, marker_level, median);
    const double contrast = median - marker_level;
    if (contrast < kMinContrastShare * m.contrast) return fix;
    const double threshold = marker_level + m.threshold_share * contrast;
    double sw = 0, sx = 0, sy = 0;
    int count = 0;
    const int ww = w.x1 - w.x0;
    for (int yy = w.y0; yy < w.y1; ++yy) {
      const double* row = window_levels.data() + static_cast<size_t>(yy - w.y0) * ww;
      for (int i = 0; i < ww; ++i) {
        const double d = threshold - row[i];
        if (d <= 0.0) continue;
        sw += d;
        sx += d * (w.x0 + i + 0.5);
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
  const double area = static_cast<double>(patch) * patch;
  for (int py = w.y0; py + patch <= w.y1; py += step) {
    for (int px = w.x0; px + patch <= w.x1; px += step) {
      double s = 0.0;
      for (int yy = py; yy < py + patch; ++yy)
        for (int xx = px; xx < px + patch; ++xx) s += level(f, m.dark, xx, yy);
      const double d = std::hypot(px + 0.5 * patch - x, py + 0.5 * patch - y);
      s += area * kSearchDistancePenalty * m.contrast * d / std::max(radius_px, 1.0);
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
