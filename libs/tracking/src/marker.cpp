#include "marker.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "pixel_levels.hpp"

namespace endoservo::tracking::marker {

namespace {

using levels::kPolarities;

using levels::level;
using levels::Window;
using levels::windowAt;

// A marker pixel is beyond the ring's 2nd percentile by at least this many grey levels: the
// ring holds walls, shaft and noise, and the coil is darker than all of them.
constexpr double kRingPercentile = 0.02;
constexpr double kMarkerMarginGrey = 8.0;
// Fewer pixels than this is noise; more than this share of the box is not a compact marker.
constexpr int kMinMarkerPixels = 8;
// A radio-opaque coil stands out by at least this much from the ring's median (the shared
// sequences' markers: 74-153 grey levels; a natural scene's dark spot less).
constexpr double kMinMarkerContrastGrey = 32.0;
constexpr double kMaxMarkerBoxShare = 0.5;
// The marker's centroid lies within this share of the box size from the box centre (the
// operator boxed the marker), and its spread within this share of the box's smaller side.
constexpr double kMaxCentroidOffsetShare = 0.3;
constexpr double kMaxSpreadShare = 0.4;
// Less contrast than this share of the init contrast is not the marker (it left the window,
// or the window holds noise only); so is less than this share of its pixel count.
constexpr double kMinContrastShare = 0.45;
constexpr double kMinPixelShare = 0.3;
// The centring window's background is its median level, unless the wire near the tip fills
// half the window (a J hook curled beside its shaft, a loop of wire buckled behind a pressed
// tip, in a small frame whose marker is a few pixels): the median is then the wire's level and
// the marker's contrast seems to halve. A median short of this share of the marker's init
// contrast past the blob's level is not the background, and the median of the levels past it
// is: the wire lies 0.35-0.45 of the contrast past the marker's level (config/sim.yaml's wire
// 85 and coil 40 on 170, and at 512 px the 3 px wire blurred into the background), short of it.
constexpr double kBackgroundCutShare = 0.7;
// A blob is as dark as the marker at init when its level is within this share of the init
// contrast of the init level (a blurred marker in a push is paler by a third or more).
constexpr double kSameLevelShare = 0.15;
// The levels past the cut are the background only when they hold at least this share of the
// window (fewer are noise in a window all wire, where the median's contrast stays).
constexpr double kMinBackgroundShare = 0.2;
// Centroid iterations (each re-centres the window), and the shift that ends them (px).
constexpr int kCentreIterations = 4;
constexpr double kCentreStopPx = 0.25;
// The wide search prefers patches near where it was asked to look: a patch at the full
// search radius must be darker by this share of the marker's contrast to win (a dark clip or
// a bone edge farther away is not the tip that moved a little).
constexpr double kSearchDistancePenalty = 0.5;
// Patches the wide search keeps, to try in turn when a blob is excluded.
constexpr int kSearchCandidates = 4;
// The blob's thresholds, as shares of the model's threshold share, tried in turn until the
// blob at the start stands alone in the window (a marker over a lead parts from it at a
// darker threshold).
constexpr double kBlobThresholdScales[] = {1.0, 0.6, 0.35};
// The threshold lies at least this share of the init's contrast past the marker's init level
// (seen from the window's median), so that a marker paler than a clip beside it passes.
constexpr double kModelThresholdShare = 0.6;
// A marker is solid when its largest connected component holds this share of its pixels.
constexpr double kSolidShare = 0.5;
// A blob with more pixels than this share of the marker's blob at init (as the centring saw
// it) is the marker merged with a clip or a crossing beside it: its centroid is then taken
// over the pixels within the marker's reach of the start only (a flat kernel of the marker's
// core, iterated by the centring), so the clip's pixels beyond that reach do not pull it. A
// marker alone keeps its whole blob, and its centroid as at init.
constexpr double kMergedPixelShare = 1.2;
// The marker's reach: this many marker spreads plus px. A bar's half length is 1.73 spreads;
// a reach of a little over one spread holds the marker's core and leaves out a clip touching
// its side (below 1.0 spread the centring loses the marker at the highest noise).
constexpr double kReachSpreads = 1.1;
constexpr double kReachMarginPx = 1.0;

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


/// The pixels past a threshold in a window that form the blob at the start (the component
/// nearest it), weighted by how far past the threshold each is.
struct Blob {
  double weight = 0.0, sx = 0.0, sy = 0.0;  ///< sum of weights and of weighted coordinates
  int pixels = 0;
  bool touches_border = false;  ///< reaches the window's border
  /// Leaves the window at two places or more: a lead passing through, or merged with one (the
  /// marker with its own wire leaves at one).
  bool passes_through = false;
};

/// Runs of pixels labelled `id` on the window's outermost ring, walked around it.
int borderRuns(const std::vector<int>& label, int ww, int hh, int id) {
  int runs = 0;
  bool in_run = false, first_in = false;
  const int perimeter = 2 * (ww + hh) - 4;
  for (int k = 0; k < perimeter; ++k) {
    int x = 0, y = 0;
    if (k < ww) {
      x = k;
    } else if (k < ww + hh - 1) {
      x = ww - 1;
      y = k - ww + 1;
    } else if (k < 2 * ww + hh - 2) {
      x = ww - 1 - (k - (ww + hh - 1)) - 1;
      y = hh - 1;
    } else {
      y = hh - 1 - (k - (2 * ww + hh - 2)) - 1;
    }
    const bool in = label[static_cast<size_t>(y) * ww + x] == id;
    if (k == 0) first_in = in;
    if (in && !in_run) ++runs;
    in_run = in;
  }
  // The ring is a loop: a run through its start was counted twice.
  if (runs > 1 && first_in && in_run) --runs;
  return runs;
}

/// The part of component `id` (labels `seen`) within the marker's reach of (x, y): the marker
/// of a blob merged with a clip or a crossing. Keeps `whole`'s border flags; `whole` itself
/// when too few of its pixels lie within reach.
Blob withinReach(const MarkerModel& m, const Window& w, const std::vector<double>& lv,
                 const std::vector<int>& seen, int id, const Blob& whole, double x, double y,
                 double threshold) {
  const double reach = kReachSpreads * m.spread_px + kReachMarginPx;
  const int ww = w.width();
  Blob part = whole;
  part.weight = part.sx = part.sy = 0.0;
  part.pixels = 0;
  for (size_t i = 0; i < lv.size(); ++i) {
    if (seen[i] != id) continue;
    const double px = w.x0 + static_cast<double>(i % static_cast<size_t>(ww)) + 0.5;
    const double py = w.y0 + static_cast<double>(i / static_cast<size_t>(ww)) + 0.5;
    if (std::hypot(px - x, py - y) > reach) continue;
    const double d = threshold - lv[i];
    part.weight += d;
    part.sx += d * px;
    part.sy += d * py;
    ++part.pixels;
  }
  return part.pixels >= kMinPixelShare * m.pixel_count ? part : whole;
}

/// The blob at (x, y) in window `w` at the threshold marker level + share * contrast: of the
/// connected components (8-neighbours) of pixels past the threshold with at least the
/// marker's least pixel count, the one nearest (x, y). A lead wire or a clip beside the
/// marker is another component and does not pull the centroid; where the marker's blob leaves
/// the window (joined to its shaft or to a lead), a darker threshold parts them. `lv`: the
/// window's levels, row by row.
Blob blobAt(const MarkerModel& m, const Window& w, const std::vector<double>& lv, double x,
            double y, double marker_level, double contrast) {
  const int ww = w.width(), hh = w.height();
  thread_local std::vector<int> seen;  // component label + 1, 0: none
  thread_local std::vector<int> stack;
  const double lx = x - w.x0, ly = y - w.y0;
  const int min_pixels = static_cast<int>(std::ceil(kMinPixelShare * m.pixel_count));
  Blob out;
  for (const double share_scale : kBlobThresholdScales) {
    // From the window's darkest pixels, but never below the marker's own contrast at init
    // seen from the window's median: a clip darker than the marker sets the darkest level.
    const double median = marker_level + contrast;
    const double own = marker_level + share_scale * m.threshold_share * contrast;
    const double threshold =
        m.solid ? std::max(own, median - (1.0 - share_scale * kModelThresholdShare) * m.contrast)
                : own;
    if (!m.solid) {
      // Not a solid marker (a dark texture's specks, not a coil): the centroid of every pixel
      // past the threshold, as such a target's "marker" was seen at init.
      Blob all;
      for (size_t i = 0; i < lv.size(); ++i) {
        const double d = threshold - lv[i];
        if (d <= 0.0) continue;
        all.weight += d;
        all.sx += d * (w.x0 + static_cast<double>(i % static_cast<size_t>(ww)) + 0.5);
        all.sy += d * (w.y0 + static_cast<double>(i / static_cast<size_t>(ww)) + 0.5);
        ++all.pixels;
      }
      return all;
    }
    seen.assign(lv.size(), 0);
    int id = 0;
    Blob best;
    int best_id = 0;
    double best_key = 1e300;
    for (size_t start = 0; start < lv.size(); ++start) {
      if (seen[start] || lv[start] >= threshold) continue;
      Blob b;
      double nearest = 1e300;
      ++id;
      stack.clear();
      stack.push_back(static_cast<int>(start));
      seen[start] = id;
      while (!stack.empty()) {
        const int p = stack.back();
        stack.pop_back();
        const int px = p % ww, py = p / ww;
        const double d = threshold - lv[static_cast<size_t>(p)];
        b.weight += d;
        b.sx += d * (w.x0 + px + 0.5);
        b.sy += d * (w.y0 + py + 0.5);
        ++b.pixels;
        const double ex = px + 0.5 - lx, ey = py + 0.5 - ly;
        nearest = std::min(nearest, ex * ex + ey * ey);  // squared: compared only
        if (px == 0 || py == 0 || px == ww - 1 || py == hh - 1) b.touches_border = true;
        for (int j = -1; j <= 1; ++j) {
          for (int i = -1; i <= 1; ++i) {
            const int nx = px + i, ny = py + j;
            if (nx < 0 || ny < 0 || nx >= ww || ny >= hh) continue;
            const size_t n = static_cast<size_t>(ny) * ww + nx;
            if (seen[n] || lv[n] >= threshold) continue;
            seen[n] = id;
            stack.push_back(static_cast<int>(n));
          }
        }
      }
      if (b.pixels < min_pixels) continue;
      b.passes_through = b.touches_border && borderRuns(seen, ww, hh, id) >= 2;
      // The nearest: a tip moving as predicted is at the start, a clip beside it is not.
      if (nearest < best_key) {
        best_key = nearest;
        best = b;
        best_id = id;
      }
    }
    if (best.pixels == 0) return out;
    if (m.centred_pixels > 0 && best.pixels > kMergedPixelShare * m.centred_pixels) {
      best = withinReach(m, w, lv, seen, best_id, best, x, y, threshold);
    }
    // Leaving the window (the shaft or a lead joined to it): a darker threshold parts the
    // marker from it; when none does, the darkest threshold's blob.
    if (!best.touches_border) return best;
    out = best;
  }
  return out;
}

/// The share of the pixels below `cut` (3x3 means) in window `w` that the largest connected
/// component of them (8-neighbours) holds.
double largestComponentShare(const ImageView& f, bool dark, const Window& w, double cut) {
  const int ww = w.width(), hh = w.height();
  std::vector<int> mark(static_cast<size_t>(ww) * hh, 0), stack;
  int total = 0;
  for (int y = 0; y < hh; ++y) {
    for (int x = 0; x < ww; ++x) {
      if (smoothLevel(f, dark, w.x0 + x, w.y0 + y) < cut) {
        mark[static_cast<size_t>(y) * ww + x] = 1;
        ++total;
      }
    }
  }
  int largest = 0;
  for (size_t start = 0; start < mark.size(); ++start) {
    if (mark[start] != 1) continue;
    int size = 0;
    stack.assign(1, static_cast<int>(start));
    mark[start] = 2;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      ++size;
      const int px = p % ww, py = p / ww;
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
          const int nx = px + i, ny = py + j;
          if (nx < 0 || ny < 0 || nx >= ww || ny >= hh) continue;
          const size_t n = static_cast<size_t>(ny) * ww + nx;
          if (mark[n] != 1) continue;
          mark[n] = 2;
          stack.push_back(static_cast<int>(n));
        }
      }
    }
    largest = std::max(largest, size);
  }
  return total > 0 ? static_cast<double>(largest) / total : 0.0;
}

}  // namespace

MarkerModel detect(const ImageView& f, const Box& box, double ring_margin) {
  MarkerModel best;
  const double hx = 0.5 * box.width, hy = 0.5 * box.height;
  const Window inner = windowAt(f, box.cx, box.cy, hx, hy);
  const Window outer = windowAt(f, box.cx, box.cy, hx * (1.0 + 2.0 * ring_margin),
                                hy * (1.0 + 2.0 * ring_margin));
  if (inner.empty() || outer.area() <= inner.area()) return best;
  for (const bool dark : kPolarities) {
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
    if (contrast < kMinMarkerContrastGrey) continue;
    if (best.present && contrast <= best.contrast) continue;
    best.present = true;
    best.solid = largestComponentShare(f, dark, inner, cut) >= kSolidShare;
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

namespace {

/// The median of the levels at or past `cut` in a 256-bin histogram of `n` levels; -1 when
/// fewer than kMinBackgroundShare of them are (too few to be the window's background).
double backgroundAbove(const int (&hist)[256], int n, double cut) {
  const int first = std::clamp(static_cast<int>(std::ceil(cut)), 0, 255);
  int above = 0;
  for (int v = first; v < 256; ++v) above += hist[v];
  if (above < kMinBackgroundShare * n) return -1.0;
  for (int v = first, cum = 0; v < 256; ++v) {
    cum += hist[v];
    if (2 * cum > above) return v;
  }
  return -1.0;
}

}  // namespace

MarkerFix centre(const ImageView& f, const MarkerModel& m, double x, double y,
                 double radius_px) {
  MarkerFix fix;
  if (!m.present) return fix;
  const bool direct = f.format == PixelFormat::kGrey8;
  thread_local std::vector<double> lv;  // the window's levels, for the blob
  double cx = x, cy = y;
  for (int it = 0; it < kCentreIterations; ++it) {
    const Window w = windowAt(f, cx, cy, radius_px, radius_px);
    if (w.area() < 4 * kMinMarkerPixels) return fix;
    // The window's levels, and as a 256-bin histogram: the background level and the mean of
    // the darkest k from it in one pass over the pixels (no sort).
    int hist[256] = {0};
    lv.resize(static_cast<size_t>(w.area()));
    size_t i = 0;
    for (int yy = w.y0; yy < w.y1; ++yy) {
      const uint8_t* row = f.data + static_cast<size_t>(yy) * f.stride_bytes;
      for (int xx = w.x0; xx < w.x1; ++xx, ++i) {
        if (direct) {
          const int v = m.dark ? row[xx] : 255 - row[xx];
          lv[i] = v;
          ++hist[v];
        } else {
          lv[i] = level(f, m.dark, xx, yy);
          ++hist[static_cast<int>(std::lround(lv[i]))];
        }
      }
    }
    const int n = w.area();
    const int k = std::clamp(m.pixel_count, 1, std::max(1, n / 4));
    double dark_sum = 0.0;
    int taken = 0, cum = 0, median = 255;
    bool have_median = false;
    for (int v = 0; v < 256; ++v) {
      if (taken < k) {
        const int use = std::min(hist[v], k - taken);
        dark_sum += static_cast<double>(use) * v;
        taken += use;
      }
      cum += hist[v];
      if (!have_median && 2 * cum > n) {
        median = v;
        have_median = true;
      }
    }
    const double marker_level = dark_sum / std::max(taken, 1);
    const double contrast = median - marker_level;
    // How dark the blob is against the window's background, however much wire it holds: where
    // the window's median falls short of the cut (the wire fills half the window) and the blob
    // is as dark as the marker was at init, the background is the median past the cut. A pale
    // blob (a blurred or half-hidden marker, a lead) keeps the median's contrast.
    const double cut = marker_level + kBackgroundCutShare * m.contrast;
    const bool as_dark_as_init =
        m.centred_level >= 0.0 && marker_level <= m.centred_level + kSameLevelShare * m.contrast;
    const double background = median < cut && as_dark_as_init ? backgroundAbove(hist, n, cut) : -1.0;
    const double seen_contrast = std::max(contrast, background - marker_level);
    if (seen_contrast < kMinContrastShare * m.contrast) return fix;
    const Blob blob = blobAt(m, w, lv, cx, cy, marker_level, contrast);
    const double sw = blob.weight, sx = blob.sx, sy = blob.sy;
    const int count = blob.pixels;
    if (count < kMinPixelShare * m.pixel_count || !(sw > 0.0)) return fix;
    const double nx = sx / sw, ny = sy / sw;
    const double shift = std::hypot(nx - cx, ny - cy);
    cx = nx;
    cy = ny;
    fix.found = true;
    fix.x = cx;
    fix.y = cy;
    fix.contrast = contrast;
    fix.level = marker_level;
    fix.pixels = count;
    fix.standalone = !blob.passes_through;
    fix.strength = std::min(1.0, seen_contrast / m.contrast) *
                   std::min(1.0, static_cast<double>(count) / m.pixel_count);
    // The same pixels again (the window has not moved by a pixel) give the same blob.
    const Window next = windowAt(f, cx, cy, radius_px, radius_px);
    const bool same_window = next.x0 == w.x0 && next.y0 == w.y0 && next.x1 == w.x1 && next.y1 == w.y1;
    if (shift < kCentreStopPx || same_window) break;
  }
  return fix;
}

MarkerFix search(const ImageView& f, const MarkerModel& m, double x, double y,
                 double radius_px, double centre_radius_px, double exclude_x, double exclude_y,
                 double exclude_r_px) {
  MarkerFix none;
  if (!m.present) return none;
  const Window w = windowAt(f, x, y, radius_px, radius_px);
  if (w.empty()) return none;
  // The darkest marker-sized patch: box sums of the level over a patch of the marker's size,
  // on a grid of half that size (the centring then finds the exact centroid).
  const int patch = std::max(3, static_cast<int>(std::lround(2.0 * m.spread_px)));
  const int step = std::max(1, patch / 2);
  // Summed-area table of the window's levels: each patch sum in O(1).
  const int ww = w.width(), hh = w.height();
  thread_local std::vector<double> integral;
  integral.assign(static_cast<size_t>(ww + 1) * (hh + 1), 0.0);
  for (int yy = 0; yy < hh; ++yy) {
    double row_sum = 0.0;
    for (int xx = 0; xx < ww; ++xx) {
      row_sum += level(f, m.dark, w.x0 + xx, w.y0 + yy);
      integral[static_cast<size_t>(yy + 1) * (ww + 1) + xx + 1] =
          integral[static_cast<size_t>(yy) * (ww + 1) + xx + 1] + row_sum;
    }
  }
  auto patchSum = [&](int px, int py) {
    const size_t s0 = static_cast<size_t>(py) * (ww + 1), s1 = static_cast<size_t>(py + patch) * (ww + 1);
    return integral[s1 + px + patch] - integral[s1 + px] - integral[s0 + px + patch] +
           integral[s0 + px];
  };
  // The best few patches, each a patch apart from the others: with a blob excluded, the
  // centring from the best patch may slide back onto it, and the next is tried.
  struct Patch {
    double sum = 1e300, x = 0.0, y = 0.0;
  };
  Patch best[kSearchCandidates];
  const double area = static_cast<double>(patch) * patch;
  for (int py = 0; py + patch <= hh; py += step) {
    for (int px = 0; px + patch <= ww; px += step) {
      const double cx = w.x0 + px + 0.5 * patch, cy = w.y0 + py + 0.5 * patch;
      if (exclude_r_px > 0.0 && std::hypot(cx - exclude_x, cy - exclude_y) <= exclude_r_px) {
        continue;
      }
      const double d = std::hypot(cx - x, cy - y);
      const double sum = patchSum(px, py) +
                         area * kSearchDistancePenalty * m.contrast * d / std::max(radius_px, 1.0);
      // Replaces a near patch it beats, else the worst when it beats that.
      int slot = -1;
      for (int k = 0; k < kSearchCandidates; ++k) {
        if (best[k].sum < 1e300 && std::hypot(best[k].x - cx, best[k].y - cy) < patch) {
          slot = sum < best[k].sum ? k : -2;
          break;
        }
      }
      if (slot == -2) continue;
      if (slot < 0) {
        slot = 0;
        for (int k = 1; k < kSearchCandidates; ++k) {
          if (best[k].sum > best[slot].sum) slot = k;
        }
        if (sum >= best[slot].sum) continue;
      }
      best[slot] = Patch{sum, cx, cy};
    }
  }
  std::sort(best, best + kSearchCandidates, [](const Patch& a, const Patch& b) { return a.sum < b.sum; });
  if (best[0].sum >= 1e300) return none;
  const int tries = exclude_r_px > 0.0 ? kSearchCandidates : 1;
  for (int k = 0; k < tries && best[k].sum < 1e300; ++k) {
    const MarkerFix fix = centre(f, m, best[k].x, best[k].y, centre_radius_px);
    if (!fix.found) continue;
    if (exclude_r_px > 0.0 && std::hypot(fix.x - exclude_x, fix.y - exclude_y) <= exclude_r_px) {
      continue;
    }
    return fix;
  }
  return exclude_r_px > 0.0 ? none : centre(f, m, best[0].x, best[0].y, centre_radius_px);
}

}  // namespace endoservo::tracking::marker
