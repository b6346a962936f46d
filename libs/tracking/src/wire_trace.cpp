#include "wire_trace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pixel_levels.hpp"

namespace endoservo::tracking::wire_trace {

namespace {

// The fan of headings tried at each step, radians either side of the current heading: wide
// enough for the bend of a J tip or a vessel's curve over a step, narrow enough that a lead
// crossing at more than this angle is not taken.
constexpr double kFanStepRad = 0.3;
constexpr int kFanSide = 2;  // headings -2..2 fan steps
// A turn costs this many grey levels per fan step, so that on a uniform wire the walk goes
// straight (quantum noise would otherwise make it wander from side to side).
constexpr double kTurnCostGrey = 3.0;
// Steps above the threshold crossed before the walk ends (a noisy pixel or a faint piece).
constexpr int kMaxGapSteps = 2;
// Pixels from the image border inside which an end is not a free end (the wire runs on out).
constexpr int kBorderMarginPx = 3;

int toPixel(double v) { return static_cast<int>(std::floor(v)); }

}  // namespace

double crossLevel(const ImageView& f, bool dark, int x, int y) {
  static constexpr int kOffsets[5][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  double s = 0.0;
  int n = 0;
  for (const auto& o : kOffsets) {
    const int xx = x + o[0], yy = y + o[1];
    if (xx < 0 || yy < 0 || xx >= f.width || yy >= f.height) continue;
    s += levels::level(f, dark, xx, yy);
    ++n;
  }
  return n > 0 ? s / n : 255.0;
}

Trace walk(const ImageView& f, bool dark, double x, double y, double dx, double dy,
           double threshold, double max_length_px) {
  Trace t;
  const double norm = std::hypot(dx, dy);
  if (!(norm > 0.0) || !std::isfinite(x) || !std::isfinite(y)) return t;
  dx /= norm;
  dy /= norm;
  t.points[0] = {x, y};
  t.count = 1;
  t.end = {x, y};
  t.dir_x = dx;
  t.dir_y = dy;
  const int max_steps = std::min(kMaxSteps, static_cast<int>(max_length_px / kStepPx));
  double px = x, py = y;
  int gap = 0;
  bool rose = false;
  for (int step = 0; step < max_steps; ++step) {
    double best = std::numeric_limits<double>::max(), best_level = 255.0;
    double bx = px, by = py;
    for (int k = -kFanSide; k <= kFanSide; ++k) {
      const double a = k * kFanStepRad, c = std::cos(a), s = std::sin(a);
      const double hx = c * dx - s * dy, hy = s * dx + c * dy;
      const double qx = px + kStepPx * hx, qy = py + kStepPx * hy;
      if (qx < 0.0 || qy < 0.0 || qx >= f.width || qy >= f.height) continue;
      const double lv = crossLevel(f, dark, toPixel(qx), toPixel(qy));
      t.pixels_read += 5;
      const double score = lv + kTurnCostGrey * std::abs(k);
      if (score < best) {
        best = score;
        best_level = lv;
        bx = qx;
        by = qy;
      }
    }
    if (best == std::numeric_limits<double>::max()) break;  // the border ahead
    if (best_level > threshold) {
      if (++gap > kMaxGapSteps) {
        rose = true;
        break;
      }
      bx = px + kStepPx * dx;  // across the gap, straight on
      by = py + kStepPx * dy;
    }
    // The heading follows the step half-way: a noisy step does not turn the walk.
    const double sx = (bx - px) / kStepPx, sy = (by - py) / kStepPx;
    const double nx = dx + sx, ny = dy + sy, nn = std::hypot(nx, ny);
    if (nn > 0.0) {
      dx = nx / nn;
      dy = ny / nn;
    }
    px = bx;
    py = by;
    t.points[static_cast<size_t>(t.count++)] = {px, py};
    if (best_level <= threshold) {
      gap = 0;
      t.end = {px, py};
      t.length_px = kStepPx * (t.count - 1);
      t.dir_x = dx;
      t.dir_y = dy;
    }
  }
  // Points past the last one on the wire (the gap the walk ended in) are not the wire.
  while (t.count > 1 && (t.points[static_cast<size_t>(t.count - 1)].x != t.end.x ||
                         t.points[static_cast<size_t>(t.count - 1)].y != t.end.y)) {
    --t.count;
  }
  const int ex = toPixel(t.end.x), ey = toPixel(t.end.y);
  t.free_end = rose && ex >= kBorderMarginPx && ey >= kBorderMarginPx &&
               ex < f.width - kBorderMarginPx && ey < f.height - kBorderMarginPx;
  return t;
}

double distanceTo(const Trace& t, double x, double y) {
  double best = std::numeric_limits<double>::max();
  for (int i = 0; i < t.count; ++i) {
    const Point& p = t.points[static_cast<size_t>(i)];
    best = std::min(best, std::hypot(p.x - x, p.y - y));
  }
  return best;
}

}  // namespace endoservo::tracking::wire_trace
