#include "wire_tip.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <vector>

#include "pixel_levels.hpp"

namespace endoservo::tracking::wire_tip {

namespace {

using levels::kPolarities;

using levels::level;
using levels::Window;
using levels::windowAt;

// The wire level is the mean of the darkest share of the box (a wire crossing a box covers at
// least this much of it), its surroundings the ring's median; a wire needs this contrast.
constexpr double kWireShare = 0.08;
constexpr double kMinContrastGrey = 12.0;
// Wire pixels are below the level halfway between the wire and the next structure: the level
// at this percentile of the window (a contrast-filled vessel or a shadow under the wire when
// there is one, the background otherwise), so that the mask stays on the wire alone.
constexpr double kThresholdShare = 0.5;
constexpr double kNextLevelPercentile = 0.3;
// A wire in the box is at least this share of the box's side long (along the wire), and
// thin: its pixels over its length (its mean width) at most this share of the box's side (a
// pedestrian's legs or a car's shadow leave a box too, but are not lines).
constexpr double kMinLengthShare = 0.3;
constexpr double kMaxWidthShare = 0.35;
// Less contrast than this share of the init's: the wire is not in the window.
constexpr double kMinContrastShare = 0.45;
// A free end is at least this many px from the window's border (an end on the border runs on
// out of view: a shaft or a crossing wire).
constexpr int kBorderMarginPx = 2;
// The wire's local direction at the tip: towards its points this many px back along the wire
// (or half the wire's length in view, when shorter).
constexpr double kAxisBackPx = 8.0;
// The tip point is the mean of the wire pixels within this many px (along the wire) of the
// farthest one: sub-pixel, and steadier than a single noisy pixel.
constexpr double kEndAveragePx = 2.0;

/// Levels of a window, smoothed by a 3x3 mean (quantum noise would break the wire into
/// pieces), row-major.
void smoothedLevels(const ImageView& f, bool dark, const Window& w, std::vector<double>& out) {
  const int ww = w.width(), hh = w.height();
  thread_local std::vector<double> raw;  // reused: no allocation per frame once grown
  raw.resize(static_cast<size_t>(ww) * hh);
  for (int y = 0; y < hh; ++y)
    for (int x = 0; x < ww; ++x) raw[static_cast<size_t>(y) * ww + x] = level(f, dark, w.x0 + x, w.y0 + y);
  out.assign(raw.size(), 0.0);
  for (int y = 0; y < hh; ++y) {
    for (int x = 0; x < ww; ++x) {
      double s = 0.0;
      int n = 0;
      for (int j = std::max(0, y - 1); j <= std::min(hh - 1, y + 1); ++j)
        for (int i = std::max(0, x - 1); i <= std::min(ww - 1, x + 1); ++i) {
          s += raw[static_cast<size_t>(j) * ww + i];
          ++n;
        }
      out[static_cast<size_t>(y) * ww + x] = s / n;
    }
  }
}

double darkestMean(std::vector<double> v, size_t k) {
  k = std::clamp<size_t>(k, 1, v.size());
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k - 1), v.end());
  double s = 0.0;
  for (size_t i = 0; i < k; ++i) s += v[i];
  return s / static_cast<double>(k);
}

double percentile(std::vector<double> v, double share) {
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(share * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(i), v.end());
  return v[i];
}
double medianOf(std::vector<double> v) { return percentile(std::move(v), 0.5); }

/// Geodesic distances (8-connected BFS, 1 per step) from `sources` over the pixels where
/// `member` is non-zero (row-major, ww x hh); -1 elsewhere and where unreachable. From one
/// seed over the mask, the pixels reached are the seed's connected component.
template <typename Member>
std::vector<int> geodesic(const std::vector<Member>& member, int ww, int hh,
                          const std::vector<int>& sources) {
  std::vector<int> dist(member.size(), -1);
  std::deque<int> q;
  for (int s : sources) {
    dist[static_cast<size_t>(s)] = 0;
    q.push_back(s);
  }
  while (!q.empty()) {
    const int p = q.front();
    q.pop_front();
    const int x = p % ww, y = p / ww;
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i) {
        const int nx = x + i, ny = y + j;
        if (nx < 0 || ny < 0 || nx >= ww || ny >= hh) continue;
        const int n = ny * ww + nx;
        if (!member[static_cast<size_t>(n)] || dist[static_cast<size_t>(n)] >= 0) continue;
        dist[static_cast<size_t>(n)] = dist[static_cast<size_t>(p)] + 1;
        q.push_back(n);
      }
  }
  return dist;
}

/// The connected component of `mask` holding `seed`: 1 inside it, 0 elsewhere.
std::vector<int> component(const std::vector<uint8_t>& mask, int ww, int hh, int seed) {
  std::vector<int> member = geodesic(mask, ww, hh, {seed});
  for (int& m : member) m = m >= 0 ? 1 : 0;
  return member;
}

/// Runs of component pixels on the window's outermost ring, walked around the perimeter;
/// each run as its pixel indices.
std::vector<std::vector<int>> borderRuns(const std::vector<int>& member, int ww, int hh) {
  std::vector<int> perimeter;
  for (int x = 0; x < ww; ++x) perimeter.push_back(x);
  for (int y = 1; y < hh; ++y) perimeter.push_back(y * ww + ww - 1);
  for (int x = ww - 2; x >= 0; --x) perimeter.push_back((hh - 1) * ww + x);
  for (int y = hh - 2; y >= 1; --y) perimeter.push_back(y * ww);
  std::vector<std::vector<int>> runs;
  std::vector<int> current;
  for (int p : perimeter) {
    if (member[static_cast<size_t>(p)]) {
      current.push_back(p);
    } else if (!current.empty()) {
      runs.push_back(current);
      current.clear();
    }
  }
  if (!current.empty()) {
    // The perimeter is a loop: a run through its start joins the first run.
    if (!runs.empty() && member[static_cast<size_t>(perimeter.front())]) {
      runs.front().insert(runs.front().end(), current.begin(), current.end());
    } else {
      runs.push_back(current);
    }
  }
  return runs;
}

struct EndPoint {
  bool ok = false;
  double x = 0.0, y = 0.0;  // window coordinates (pixel centres)
  int distance = 0;
};

/// The component pixel farthest along the wire from the sources, away from the border, within
/// `max_r` px of (px, py) (window coordinates; max_r < 0: anywhere); averaged over its last px.
EndPoint freeEnd(const std::vector<int>& dist, int ww, int hh, double px, double py,
                 double max_r) {
  int best = -1;
  for (size_t i = 0; i < dist.size(); ++i) {
    if (dist[i] < 0) continue;
    const int x = static_cast<int>(i) % ww, y = static_cast<int>(i) / ww;
    if (x < kBorderMarginPx || y < kBorderMarginPx || x >= ww - kBorderMarginPx ||
        y >= hh - kBorderMarginPx) {
      continue;
    }
    if (max_r >= 0.0 && std::hypot(x + 0.5 - px, y + 0.5 - py) > max_r) continue;
    best = std::max(best, dist[i]);
  }
  EndPoint e;
  if (best < 0) return e;
  double sx = 0, sy = 0;
  int n = 0;
  for (size_t i = 0; i < dist.size(); ++i) {
    if (dist[i] < best - kEndAveragePx) continue;
    const int x = static_cast<int>(i) % ww, y = static_cast<int>(i) / ww;
    if (x < kBorderMarginPx || y < kBorderMarginPx || x >= ww - kBorderMarginPx ||
        y >= hh - kBorderMarginPx) {
      continue;
    }
    if (max_r >= 0.0 && std::hypot(x + 0.5 - px, y + 0.5 - py) > max_r) continue;
    sx += x + 0.5;
    sy += y + 0.5;
    ++n;
  }
  e.ok = n > 0;
  e.x = sx / std::max(n, 1);
  e.y = sy / std::max(n, 1);
  e.distance = best;
  return e;
}

/// Unit vector from the end towards the wire a few px back along it (window coordinates).
bool localAxis(const std::vector<int>& dist, int ww, const EndPoint& end, double& dx,
               double& dy) {
  const double back = std::min(kAxisBackPx, 0.5 * end.distance);
  const int d0 = static_cast<int>(std::lround(end.distance - back));
  double sx = 0, sy = 0;
  int n = 0;
  for (size_t i = 0; i < dist.size(); ++i) {
    if (dist[i] < d0 - 1 || dist[i] > d0 + 1) continue;
    sx += static_cast<int>(i) % ww + 0.5;
    sy += static_cast<int>(i) / ww + 0.5;
    ++n;
  }
  if (n == 0) return false;
  const double ax = sx / n - end.x, ay = sy / n - end.y, norm = std::hypot(ax, ay);
  if (!(norm > 0.0)) return false;
  dx = ax / norm;
  dy = ay / norm;
  return true;
}

void runCentre(const std::vector<int>& run, int ww, double& x, double& y) {
  double sx = 0, sy = 0;
  for (int p : run) {
    sx += p % ww + 0.5;
    sy += p / ww + 0.5;
  }
  x = sx / static_cast<double>(run.size());
  y = sy / static_cast<double>(run.size());
}

/// The mask pixel nearest (px, py) within `max_r` (window coordinates), or -1.
int nearestMask(const std::vector<uint8_t>& mask, int ww, double px, double py, double max_r) {
  int best = -1;
  double best_d = max_r;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    const double d = std::hypot(static_cast<int>(i) % ww + 0.5 - px, static_cast<int>(i) / ww + 0.5 - py);
    if (d <= best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace

TipModel detect(const ImageView& f, const Box& box, double ring_margin) {
  TipModel best;
  const Window inner = windowAt(f, box.cx, box.cy, 0.5 * box.width, 0.5 * box.height);
  const Window outer = windowAt(f, box.cx, box.cy, 0.5 * box.width * (1.0 + 2.0 * ring_margin),
                                0.5 * box.height * (1.0 + 2.0 * ring_margin));
  if (inner.width() < 6 || inner.height() < 6) return best;
  const int ww = inner.width(), hh = inner.height();
  for (const bool dark : kPolarities) {
    std::vector<double> ring;
    for (int y = outer.y0; y < outer.y1; ++y)
      for (int x = outer.x0; x < outer.x1; ++x)
        if (!inner.contains(x, y)) ring.push_back(level(f, dark, x, y));
    if (ring.empty()) continue;
    std::vector<double> lv;
    smoothedLevels(f, dark, inner, lv);
    const double wire =
        darkestMean(lv, static_cast<size_t>(kWireShare * static_cast<double>(lv.size())));
    const double surround = medianOf(ring);
    const double contrast = surround - wire;
    if (contrast < kMinContrastGrey || (best.present && contrast <= best.contrast)) continue;
    const double next = std::min(percentile(lv, kNextLevelPercentile), surround);
    const double threshold = wire + kThresholdShare * (next - wire);
    std::vector<uint8_t> mask(lv.size());
    for (size_t i = 0; i < lv.size(); ++i) mask[i] = lv[i] < threshold;
    const int seed = nearestMask(mask, ww, 0.5 * ww, 0.5 * hh, 0.35 * std::min(ww, hh));
    if (seed < 0) continue;
    const std::vector<int> member = component(mask, ww, hh, seed);
    const auto runs = borderRuns(member, ww, hh);
    if (runs.size() != 1) continue;  // no exit (a blob) or several (a wire passing through)
    const std::vector<int> dist = geodesic(member, ww, hh, runs.front());
    const EndPoint end = freeEnd(dist, ww, hh, 0.0, 0.0, -1.0);
    if (!end.ok || end.distance < kMinLengthShare * std::min(ww, hh)) continue;
    double ex = 0, ey = 0;
    runCentre(runs.front(), ww, ex, ey);
    const double n = std::hypot(ex - end.x, ey - end.y);
    if (!(n > 0.0)) continue;
    const int pixels = static_cast<int>(std::count(member.begin(), member.end(), 1));
    if (pixels > kMaxWidthShare * std::min(ww, hh) * end.distance) continue;
    double ax = 0, ay = 0;
    if (!localAxis(dist, ww, end, ax, ay)) continue;
    best.present = true;
    best.dark = dark;
    best.contrast = contrast;
    const double ox = box.cx - (inner.x0 + end.x), oy = box.cy - (inner.y0 + end.y);
    best.offset_along = ox * ax + oy * ay;
    best.offset_across = -ox * ay + oy * ax;
    best.axis_dx = ax;
    best.axis_dy = ay;
    best.exit_dx = (ex - end.x) / n;
    best.exit_dy = (ey - end.y) / n;
    best.length_in_box_px = end.distance;
    best.wire_pixels = pixels;
  }
  return best;
}

TipFix follow(const ImageView& f, const TipModel& m, double px, double py, double shaft_dx,
              double shaft_dy, double window_half_px, double max_jump_px) {
  TipFix fix;
  if (!m.present) return fix;
  const Window w = windowAt(f, px, py, window_half_px, window_half_px);
  if (w.width() < 6 || w.height() < 6) return fix;
  const int ww = w.width(), hh = w.height();
  std::vector<double> lv;
  smoothedLevels(f, m.dark, w, lv);
  // The wire's level now: the mean of as many of the darkest pixels as the wire had at init
  // (a larger share would take in vessels and shadows); its threshold from the init's
  // contrast, so that a darker structure in the window (a contrast-filled vessel) stays out.
  const double wire = darkestMean(lv, static_cast<size_t>(m.wire_pixels));
  const double surround = medianOf(lv);
  const double contrast = surround - wire;
  if (contrast < kMinContrastShare * m.contrast) return fix;
  const double next = std::min(percentile(lv, kNextLevelPercentile), wire + m.contrast);
  const double threshold = wire + kThresholdShare * (next - wire);
  std::vector<uint8_t> mask(lv.size());
  for (size_t i = 0; i < lv.size(); ++i) mask[i] = lv[i] < threshold;
  const double lx = px - w.x0, ly = py - w.y0;
  const int seed = nearestMask(mask, ww, lx, ly, max_jump_px);
  if (seed < 0) return fix;
  const std::vector<int> member = component(mask, ww, hh, seed);
  const auto runs = borderRuns(member, ww, hh);
  if (runs.empty()) return fix;
  // The shaft: the exit in the direction the shaft ran last frame.
  size_t chosen = 0;
  double best_dot = -2.0;
  for (size_t r = 0; r < runs.size(); ++r) {
    double ex = 0, ey = 0;
    runCentre(runs[r], ww, ex, ey);
    const double n = std::hypot(ex - lx, ey - ly);
    const double dot = n > 0 ? ((ex - lx) * shaft_dx + (ey - ly) * shaft_dy) / n : -1.0;
    if (dot > best_dot) {
      best_dot = dot;
      chosen = r;
    }
  }
  const std::vector<int> dist = geodesic(member, ww, hh, runs[chosen]);
  EndPoint end = freeEnd(dist, ww, hh, lx, ly, -1.0);
  if (end.ok && std::hypot(end.x - lx, end.y - ly) > max_jump_px) {
    // Farther than the motion allows: not this tip (or a crossing's end); the farthest end
    // within the allowed motion instead, flagged.
    end = freeEnd(dist, ww, hh, lx, ly, max_jump_px);
    fix.clamped = true;
  }
  if (!end.ok) return fix;
  double ex = 0, ey = 0;
  runCentre(runs[chosen], ww, ex, ey);
  const double n = std::hypot(ex - end.x, ey - end.y);
  fix.found = true;
  fix.x = w.x0 + end.x;
  fix.y = w.y0 + end.y;
  fix.exit_dx = n > 0 ? (ex - end.x) / n : shaft_dx;
  fix.exit_dy = n > 0 ? (ey - end.y) / n : shaft_dy;
  if (!localAxis(dist, ww, end, fix.axis_dx, fix.axis_dy)) {
    fix.axis_dx = fix.exit_dx;
    fix.axis_dy = fix.exit_dy;
  }
  fix.strength = std::min(1.0, contrast / m.contrast);
  return fix;
}

}  // namespace endoservo::tracking::wire_tip
