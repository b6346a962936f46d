// The ASMS tracker: the paper's per-frame algorithm (section III.C) on top of asms_core, plus
// the robustness additions documented in TrackerParams.
#include "endoservo/tracking/asms_tracker.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "endoservo/tracking/asms_core.hpp"
#include "endoservo/tracking/image_view.hpp"

namespace endoservo::tracking {

namespace {

// One mean-shift iteration may change the scale by at most this factor (either way): the
// moment estimate of a half-occluded or half-matched target would otherwise halve the box in
// one step. The per-frame bound is TrackerParams::max_scale_step.
constexpr double kMaxScaleStepPerIteration = 1.05;
// A restart (or the predicted start) must beat the plain result's similarity by this much to
// replace it, so that noise in the similarity does not make the box jump between equally good
// places (histograms of natural or fluoroscopic texture score many places alike).
constexpr double kRestartGain = 0.05;
// Search region around the kernel (px), beyond the kernel's own extent: covers the motion of
// a few px per frame without refilling the bin plane.
constexpr int kRegionSlackPx = 8;
// Displacements shorter than this (px) are not worth a second, predicted start.
constexpr double kMinPredictionPx = 1.0;
// Update rate of the reference similarity (running mean over confidently tracked frames):
// slow enough that a few bad frames do not lower the bar, fast enough to follow lighting.
constexpr double kReferenceRate = 0.05;

std::string boxText(const Box& b) {
  return "(cx=" + std::to_string(b.cx) + ", cy=" + std::to_string(b.cy) +
         ", w=" + std::to_string(b.width) + ", h=" + std::to_string(b.height) + ")";
}

double visibleFraction(double cx, double cy, double w, double h, int img_w, int img_h) {
  const double l = std::max(0.0, cx - 0.5 * w), r = std::min<double>(img_w, cx + 0.5 * w);
  const double t = std::max(0.0, cy - 0.5 * h), b = std::min<double>(img_h, cy + 0.5 * h);
  if (r <= l || b <= t || w <= 0 || h <= 0) return 0.0;
  return (r - l) * (b - t) / (w * h);
}

}  // namespace

struct AsmsTracker::Impl {
  TrackerParams params;
  bool initialised = false;
  int img_w = 0, img_h = 0;
  PixelFormat format = PixelFormat::kGrey8;
  asms::BinMapper mapper;

  // Target model.
  asms::Histogram q;           // Eq. 9, fixed from init (the paper does not update it)
  asms::Histogram background;  // ring around the target
  double a0 = 1, b0 = 1;       // target ellipse semi-axes at scale 1 (half the init box), px

  // State.
  double cx = 0, cy = 0;  // centre, px
  double s = 1;           // scale relative to the init box
  double vx = 0, vy = 0;  // last displacement per frame, px (constant-velocity prediction)
  bool lost = false;
  int frames_lost = 0;
  double reference_similarity = -1.0;  // < 0: not known yet (set by the first update)
  TrackResult last;

  // Scratch, reused every frame (no allocation once grown).
  asms::BinPlane plane, prev_plane;
  bool has_prev = false;
  asms::Histogram p, ring, sim_hist;
  std::vector<double> weights;

  struct Converged {
    double cx = 0, cy = 0, h = 1;
    int iterations = 0;
    bool ok = false;
  };
  struct Score {
    double similarity = 0;  // rho(p_target, q)
    double rho_background = 0;
    /// What candidates are ranked by: how much better the model explains the target ellipse
    /// than the background does. A plain similarity ranks a background patch whose grey levels
    /// resemble the target as high as the target itself.
    double discrimination() const { return similarity - rho_background; }
  };

  asms::Ellipse kernelAt(double x, double y, double scale) const {
    const double k = params.kernel_scale;
    return {x, y, std::max(k * scale * a0, params.min_kernel_semi_axis_px),
            std::max(k * scale * b0, params.min_kernel_semi_axis_px)};
  }

  /// Makes `pl` cover the kernel at (x, y, scale), grown by `reach` px, plus the background
  /// ring; refills it (around that point) when it does not.
  void ensureRegion(asms::BinPlane& pl, const ImageView& frame, double x, double y, double scale,
                    double reach) {
    const asms::Ellipse e = kernelAt(x, y, scale * kMaxScaleStepPerIteration);
    const double ring_x = scale * a0 * (1.0 + 2.0 * params.background_margin);
    const double ring_y = scale * b0 * (1.0 + 2.0 * params.background_margin);
    const double hx = std::max(e.a, ring_x) + 1.0, hy = std::max(e.b, ring_y) + 1.0;
    const int x0 = static_cast<int>(std::floor(x - hx)), x1 = static_cast<int>(std::ceil(x + hx));
    const int y0 = static_cast<int>(std::floor(y - hy)), y1 = static_cast<int>(std::ceil(y + hy));
    if (pl.covers(x0, y0, x1, y1) && pl.imageWidth() == frame.width) return;
    const int r = static_cast<int>(std::ceil(reach)) + kRegionSlackPx;
    pl.fill(frame, mapper, x0 - r, y0 - r, x1 + r, y1 + r);
  }

  /// Steps 1-4 of section III.C from (x, y) at scale `s_start`: returns the mode and the scale
  /// change h relative to s_start. `frame` is null for the backward run on the previous plane.
  Converged iterate(asms::BinPlane& pl, const ImageView* frame, double x, double y,
                    double s_start) {
    Converged c{x, y, 1.0, 0, false};
    const asms::Histogram* bg = params.background_weighting ? &background : nullptr;
    for (int it = 0; it < params.max_iter; ++it) {
      const double scale = s_start * c.h;
      if (frame != nullptr) ensureRegion(pl, *frame, c.cx, c.cy, scale, 0.0);
      const asms::Ellipse e = kernelAt(c.cx, c.cy, scale);
      if (asms::kernelHistogram(pl, e, params.kernel, p) <= 0.0) break;  // Eq. 10-11
      asms::binWeights(p, q, bg, weights);                                // Eq. 14
      asms::StepSums sums =
          asms::stepSums(pl, e, scale * a0, scale * b0, params.kernel, weights);  // Eq. 15
      if (!(sums.G > 0.0) && bg != nullptr) {
        // Nothing in the candidate is more target- than background-like: fall back to the
        // paper's weights for this step rather than stopping.
        asms::binWeights(p, q, nullptr, weights);
        sums = asms::stepSums(pl, e, scale * a0, scale * b0, params.kernel, weights);
      }
      double nx = 0, ny = 0, nh = 0;
      if (!asms::stepFromSums(sums, params.scale_update, c.h, nx, ny, nh)) break;  // Eq. 16-21
      nh = std::clamp(nh, c.h / kMaxScaleStepPerIteration, c.h * kMaxScaleStepPerIteration);
      nh = std::clamp(nh, 1.0 / params.max_scale_step, params.max_scale_step);
      nh = std::clamp(nh, params.min_scale / s_start, params.max_scale / s_start);
      const double shift2 = (nx - c.cx) * (nx - c.cx) + (ny - c.cy) * (ny - c.cy);
      c.cx = nx;
      c.cy = ny;
      c.h = nh;
      c.ok = true;
      c.iterations = it + 1;
      if (shift2 <= params.epsilon) break;  // step 4
    }
    return c;
  }

  /// Similarity of the target ellipse at (x, y, scale) with the model, and with the background.
  Score score(asms::BinPlane& pl, const ImageView& frame, double x, double y, double scale) {
    Score sc;
    ensureRegion(pl, frame, x, y, scale, 0.0);  // an earlier start may have moved the plane
    const asms::Ellipse e{x, y, scale * a0, scale * b0};
    if (asms::kernelHistogram(pl, e, params.kernel, sim_hist) <= 0.0) return sc;
    sc.similarity = asms::bhattacharyya(sim_hist, q);
    sc.rho_background = asms::bhattacharyya(sim_hist, background);
    return sc;
  }

  void clampInside(double& x, double& y) const {
    x = std::clamp(x, 0.5, img_w - 0.5);
    y = std::clamp(y, 0.5, img_h - 0.5);
  }

  /// Runs iterate() from every start and keeps the mode with the best similarity; a mode
  /// replaces `best` only when its similarity is above `floor` and beats best's by `gain`.
  template <size_t N>
  void bestOf(const ImageView& frame, const std::array<std::array<double, 2>, N>& starts,
              size_t count, double s_prev, Converged& best, Score& best_score, double gain,
              double floor) {
    for (size_t i = 0; i < count; ++i) {
      double x = starts[i][0], y = starts[i][1];
      clampInside(x, y);
      Converged c = iterate(plane, &frame, x, y, s_prev);
      if (!c.ok) continue;
      const Score sc = score(plane, frame, c.cx, c.cy, s_prev * c.h);
      if (visibleFraction(c.cx, c.cy, 2.0 * s_prev * c.h * a0, 2.0 * s_prev * c.h * b0, img_w,
                          img_h) < params.min_visible_fraction) {
        continue;  // a mode pushed against the border is not a better place for the target
      }
      if (!best.ok || (sc.similarity > best_score.similarity + gain && sc.similarity >= floor)) {
        best = c;
        best_score = sc;
      }
    }
  }

  TrackResult makeResult(double similarity, TrackStatus status, int iterations) const {
    TrackResult r;
    double w = std::max(s * 2.0 * a0, params.min_box_side_px);
    double h = std::max(s * 2.0 * b0, params.min_box_side_px);
    // Clip to the image so the box is always inside it.
    double l = std::max(0.0, cx - 0.5 * w), rr = std::min<double>(img_w, cx + 0.5 * w);
    double t = std::max(0.0, cy - 0.5 * h), bb = std::min<double>(img_h, cy + 0.5 * h);
    if (rr - l < 1.0) { l = std::clamp(cx - 0.5, 0.0, img_w - 1.0); rr = l + 1.0; }
    if (bb - t < 1.0) { t = std::clamp(cy - 0.5, 0.0, img_h - 1.0); bb = t + 1.0; }
    r.box = Box{0.5 * (l + rr), 0.5 * (t + bb), rr - l, bb - t};
    r.scale = s;
    r.similarity = std::clamp(std::isfinite(similarity) ? similarity : 0.0, 0.0, 1.0);
    r.status = status;
    r.iterations = iterations;
    return r;
  }

  TrackResult track(const ImageView& frame);
  TrackResult searchAfterLoss(const ImageView& frame);
  void updateBackground(const ImageView& frame);
};

AsmsTracker::AsmsTracker(TrackerParams params) : impl_(std::make_unique<Impl>()) {
  params.validate();
  impl_->params = params;
}
AsmsTracker::~AsmsTracker() = default;
AsmsTracker::AsmsTracker(AsmsTracker&&) noexcept = default;
AsmsTracker& AsmsTracker::operator=(AsmsTracker&&) noexcept = default;

void AsmsTracker::init(const ImageView& frame, const Box& box) {
  checkView(frame, "AsmsTracker::init frame");
  Impl& m = *impl_;
  if (!std::isfinite(box.cx) || !std::isfinite(box.cy) || !std::isfinite(box.width) ||
      !std::isfinite(box.height)) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) + " has a NaN or infinite value");
  }
  if (box.width < 1.0 || box.height < 1.0) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) +
                       " is smaller than one pixel (zero-size box)");
  }
  const double vis = visibleFraction(box.cx, box.cy, box.width, box.height, frame.width,
                                     frame.height);
  if (vis < m.params.min_visible_fraction || vis <= 0.0) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) + " is outside the " +
                       std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                       " image (" + std::to_string(vis * 100.0) + " % of it inside)");
  }
  m.img_w = frame.width;
  m.img_h = frame.height;
  m.format = frame.format;
  m.mapper = asms::BinMapper(frame.format, m.params.bins_per_channel, m.params.force_grey);
  const int bins = m.mapper.binCount();
  m.q.resize(bins);
  m.background.resize(bins);
  m.p.resize(bins);
  m.ring.resize(bins);
  m.sim_hist.resize(bins);
  m.weights.assign(static_cast<size_t>(bins), 0.0);
  m.a0 = 0.5 * box.width;
  m.b0 = 0.5 * box.height;
  m.cx = box.cx;
  m.cy = box.cy;
  m.clampInside(m.cx, m.cy);
  m.s = 1.0;
  m.vx = m.vy = 0.0;
  m.lost = false;
  m.frames_lost = 0;
  m.plane.invalidate();
  m.has_prev = false;
  m.ensureRegion(m.plane, frame, m.cx, m.cy, 1.0, 0.0);
  // Eq. 9: the model over the target ellipse inscribed in the box.
  if (asms::kernelHistogram(m.plane, asms::Ellipse{m.cx, m.cy, m.a0, m.b0}, m.params.kernel,
                            m.q) <= 0.0) {
    throw InvalidInput("AsmsTracker::init: box " + boxText(box) +
                       " contains no pixel centre inside the image");
  }
  m.updateBackground(frame);
  m.prev_plane.swap(m.plane);
  m.has_prev = true;
  m.initialised = true;
  m.last = m.makeResult(1.0, TrackStatus::kTracking, 0);
}

void AsmsTracker::Impl::updateBackground(const ImageView& frame) {
  const double w = s * 2.0 * a0, h = s * 2.0 * b0;
  const double mx = params.background_margin * w, my = params.background_margin * h;
  ensureRegion(plane, frame, cx, cy, s, 0.0);
  const int ix0 = static_cast<int>(std::floor(cx - 0.5 * w));
  const int iy0 = static_cast<int>(std::floor(cy - 0.5 * h));
  const int ix1 = static_cast<int>(std::ceil(cx + 0.5 * w));
  const int iy1 = static_cast<int>(std::ceil(cy + 0.5 * h));
  const int ox0 = static_cast<int>(std::floor(cx - 0.5 * w - mx));
  const int oy0 = static_cast<int>(std::floor(cy - 0.5 * h - my));
  const int ox1 = static_cast<int>(std::ceil(cx + 0.5 * w + mx));
  const int oy1 = static_cast<int>(std::ceil(cy + 0.5 * h + my));
  if (!initialised) {
    if (asms::ringHistogram(plane, ox0, oy0, ox1, oy1, ix0, iy0, ix1, iy1, background) <= 0.0) {
      // Box fills the image: no background to learn; a flat one makes the ratio neutral.
      for (int u = 0; u < background.size(); ++u) background.add(u, 1.0);
      background.normalise();
    }
    return;
  }
  if (params.background_update_rate <= 0.0) return;
  if (asms::ringHistogram(plane, ox0, oy0, ox1, oy1, ix0, iy0, ix1, iy1, ring) > 0.0) {
    background.blend(ring, params.background_update_rate);
  }
}

TrackResult AsmsTracker::Impl::track(const ImageView& frame) {
  const double s_prev = s;
  const double x_prev = cx, y_prev = cy;
  Converged best;
  Score best_score{-1.0, 0.0};
  std::array<std::array<double, 2>, 2> first{{{cx, cy}, {cx + vx, cy + vy}}};
  const bool predict = params.motion_prediction && std::hypot(vx, vy) >= kMinPredictionPx;
  // One bin plane for both starts, so they do not refill it in turn.
  ensureRegion(plane, frame, cx, cy, s_prev, predict ? std::max(std::abs(vx), std::abs(vy)) : 0.0);
  bestOf(frame, first, predict ? 2 : 1, s_prev, best, best_score, kRestartGain, 0.0);
  if (best_score.similarity < 0.0) best = Converged{cx, cy, 1.0, 0, false};
  int iterations = best.iterations;

  const double reference = reference_similarity > 0.0 ? reference_similarity : 1.0;
  if (params.multi_start && best_score.similarity < params.restart_ratio * reference) {
    // Fast motion or a distractor: restart around the position at one box size.
    const double dx = params.multi_start_radius * s_prev * 2.0 * a0;
    const double dy = params.multi_start_radius * s_prev * 2.0 * b0;
    plane.invalidate();  // grow it to hold all restarts at once
    ensureRegion(plane, frame, cx, cy, s_prev, std::max(dx, dy));
    std::array<std::array<double, 2>, 8> starts{{{cx + dx, cy},
                                                 {cx - dx, cy},
                                                 {cx, cy + dy},
                                                 {cx, cy - dy},
                                                 {cx + dx, cy + dy},
                                                 {cx - dx, cy - dy},
                                                 {cx + dx, cy - dy},
                                                 {cx - dx, cy + dy}}};
    bestOf(frame, starts, starts.size(), s_prev, best, best_score, kRestartGain,
           params.restart_ratio * reference);
    iterations = best.iterations;
  }

  // Steps 5-6: scale blending with the forward-backward check.
  double h = best.ok ? best.h : 1.0;
  bool scale_inconsistent = false;
  double s_new = (1.0 - params.gamma) * s_prev + params.gamma * h * s_prev;
  if (best.ok && std::abs(std::log(h)) > params.theta_s && has_prev) {
    const Converged back = iterate(prev_plane, nullptr, best.cx, best.cy, s_prev * h);
    const double h_back = back.ok ? back.h : 1.0;
    if (!back.ok || std::abs(std::log(h * h_back)) > params.theta_c) {
      scale_inconsistent = true;
      const double alpha = std::min(params.c1 * (1.0 / s_prev), 1.0 - params.beta);
      s_new = (1.0 - alpha - params.beta) * s_prev + alpha * 1.0 + params.beta * h * s_prev;
    }
  }
  s = std::clamp(s_new, params.min_scale, params.max_scale);
  if (best.ok) {
    cx = best.cx;
    cy = best.cy;
  }
  clampInside(cx, cy);

  const Score final_score = score(plane, frame, cx, cy, s);
  const double w = s * 2.0 * a0, hh = s * 2.0 * b0;
  const double vis = visibleFraction(cx, cy, w, hh, img_w, img_h);
  const double nvx = cx - x_prev, nvy = cy - y_prev;
  // Leaving: the box is at the border and the motion carries its prediction out.
  const bool leaving = vis < 1.0 && visibleFraction(cx + nvx, cy + nvy, w, hh, img_w, img_h) <
                                        params.min_visible_fraction;
  TrackStatus status = TrackStatus::kTracking;
  if (!best.ok || final_score.similarity < params.lost_similarity ||
      vis < params.min_visible_fraction || leaving) {
    status = TrackStatus::kLost;
  } else if (final_score.similarity < params.low_confidence_similarity || scale_inconsistent) {
    status = TrackStatus::kLowConfidence;
  }

  if (status == TrackStatus::kLost) {
    // Search from the last trusted place, not from where the failed frame ended.
    lost = true;
    frames_lost = 1;
    vx = vy = 0.0;
    cx = x_prev;
    cy = y_prev;
    s = s_prev;
  } else {
    vx = nvx;
    vy = nvy;
    if (status == TrackStatus::kTracking) {
      reference_similarity = reference_similarity < 0.0
                                 ? final_score.similarity
                                 : (1.0 - kReferenceRate) * reference_similarity +
                                       kReferenceRate * final_score.similarity;
      updateBackground(frame);
    }
  }
  return makeResult(final_score.similarity, status, iterations);
}

TrackResult AsmsTracker::Impl::searchAfterLoss(const ImageView& frame) {
  const double bw = s * 2.0 * a0, bh = s * 2.0 * b0;
  if (!params.reacquire) {
    return makeResult(score(plane, frame, cx, cy, s).similarity, TrackStatus::kLost, 0);
  }
  const double radius = std::min(params.reacquire_radius, 1.0 + frames_lost);
  const double rx = radius * bw, ry = radius * bh;
  ensureRegion(plane, frame, cx, cy, s, std::max(rx, ry) + std::max(bw, bh));
  // Starts on a grid of one box size, clipped to the image.
  Converged best;
  Score best_score{-1.0, 0.0};
  int iterations = 0;
  const int nx = static_cast<int>(std::floor(radius));
  for (int j = -nx; j <= nx; ++j) {
    for (int i = -nx; i <= nx; ++i) {
      double x = cx + i * bw, y = cy + j * bh;
      if (x < 0 || y < 0 || x > img_w || y > img_h) continue;
      clampInside(x, y);
      Converged c = iterate(plane, &frame, x, y, s);
      iterations += c.iterations;
      if (!c.ok) continue;
      const Score sc = score(plane, frame, c.cx, c.cy, s);
      if (!best.ok || sc.similarity > best_score.similarity) {
        best = c;
        best_score = sc;
      }
    }
  }
  const double reference = reference_similarity > 0.0 ? reference_similarity : 1.0;
  const bool found = best.ok && best_score.similarity >= params.reacquire_ratio * reference &&
                     best_score.similarity >= params.low_confidence_similarity &&
                     best_score.similarity > best_score.rho_background &&
                     visibleFraction(best.cx, best.cy, bw, bh, img_w, img_h) >=
                         params.min_visible_fraction;
  if (!found) {
    ++frames_lost;
    return makeResult(std::max(0.0, best_score.similarity), TrackStatus::kLost, iterations);
  }
  lost = false;
  frames_lost = 0;
  cx = best.cx;
  cy = best.cy;
  clampInside(cx, cy);
  vx = vy = 0.0;
  return makeResult(best_score.similarity, TrackStatus::kTracking, iterations);
}

TrackResult AsmsTracker::update(const ImageView& frame) {
  checkView(frame, "AsmsTracker::update frame");
  Impl& m = *impl_;
  if (!m.initialised) throw InvalidInput("AsmsTracker::update: called before init");
  if (frame.width != m.img_w || frame.height != m.img_h || frame.format != m.format) {
    throw InvalidInput("AsmsTracker::update: frame is " + std::to_string(frame.width) + "x" +
                       std::to_string(frame.height) + " " + toString(frame.format) +
                       ", the tracker was initialised on " + std::to_string(m.img_w) + "x" +
                       std::to_string(m.img_h) + " " + toString(m.format));
  }
  m.plane.invalidate();  // it holds the frame before last (swapped out below)
  m.last = m.lost ? m.searchAfterLoss(frame) : m.track(frame);
  m.prev_plane.swap(m.plane);
  m.has_prev = true;
  return m.last;
}

bool AsmsTracker::initialised() const { return impl_->initialised; }
const TrackerParams& AsmsTracker::params() const { return impl_->params; }
const TrackResult& AsmsTracker::lastResult() const { return impl_->last; }

}  // namespace endoservo::tracking
