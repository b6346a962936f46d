// The target model and the scale-adaptive mean-shift of the paper's section III.C.
#include "mean_shift.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace endoservo::tracking {

namespace {

// One mean-shift iteration may change the scale by at most this factor (either way): the
// moment estimate of a half-occluded or half-matched target would otherwise halve the box in
// one step. The per-frame bound is TrackerParams::max_scale_step.
constexpr double kMaxScaleStepPerIteration = 1.05;
// Search region around the kernel (px), beyond the kernel's own extent: covers the motion of
// a few px per frame without refilling the bin plane.
constexpr int kRegionSlackPx = 8;
// A start of the wide search after a loss maps its kernel's region grown by this share of the
// box on each side, once: its mode stays within it (a mode that would leave it is the next
// start's), so a start reads a fixed number of pixels.
constexpr double kSearchReachBoxes = 0.5;
// Moves per step size of the template hill-climb (bounds its cost: 8 correlations a move).
constexpr int kRefineMoves = 3;
// The template hill-climb runs only where the template matches at least this well (below it
// the template is noise, e.g. a colour target with the background's luminance), and moves only
// for a gain of kRefineGain, so noise in the correlation does not shake the box.
constexpr double kMinRefineCorrelation = 0.5;
constexpr double kRefineGain = 0.01;
// Template window = box grown by this many px on each side: the context gives the correlation
// the target's edges (inside a uniform box, or across a 4 px wire, it has none), but more of
// it would match the init frame's background rather than the target.
constexpr double kTemplateMarginPx = 2.0;
// Update rate of the reference score (running mean over confidently tracked frames): slow
// enough that a few bad frames do not lower the bar, fast enough to follow lighting.
constexpr double kReferenceRate = 0.05;

}  // namespace

double visibleFraction(double cx, double cy, double w, double h, int img_w, int img_h) {
  const double l = std::max(0.0, cx - 0.5 * w), r = std::min<double>(img_w, cx + 0.5 * w);
  const double t = std::max(0.0, cy - 0.5 * h), b = std::min<double>(img_h, cy + 0.5 * h);
  if (r <= l || b <= t || w <= 0 || h <= 0) return 0.0;
  return (r - l) * (b - t) / (w * h);
}

bool MeanShift::init(const ImageView& frame, const Box& box) {
  img_w_ = frame.width;
  img_h_ = frame.height;
  format_ = frame.format;
  mapper_ = asms::BinMapper(frame.format, params_.bins_per_channel, params_.force_grey);
  const int bins = mapper_.binCount();
  for (asms::Histogram* h : {&q_, &background_, &p_, &ring_, &sim_hist_}) h->resize(bins);
  weights_.assign(static_cast<size_t>(bins), 0.0);
  a0_ = 0.5 * box.width;
  b0_ = 0.5 * box.height;
  plane_.invalidate();
  ensureRegion(plane_, frame, box.cx, box.cy, 1.0, 0.0);
  // Eq. 9: the model over the target ellipse inscribed in the box.
  if (asms::kernelHistogram(plane_, asms::Ellipse{box.cx, box.cy, a0_, b0_}, params_.kernel,
                            q_) <= 0.0) {
    return false;
  }
  initBackground(frame, Pose{box.cx, box.cy, 1.0});
  asms::templateGrid(templateW(1.0), templateH(1.0), tmpl_cols_, tmpl_rows_);
  tmpl_.clear();
  reference_score_ = -10.0;
  if (!usesTemplate() || !sampleAt(plane_, &frame, box.cx, box.cy, 1.0, tmpl_)) {
    tmpl_.clear();  // box touches the border: rank by the histogram alone
  }
  prev_plane_.swap(plane_);
  return true;
}

/// The share of Vojir's background-ratio weights for the frames being tracked: a colour
/// histogram tells target from background on its own, a grey one less.
double MeanShift::backgroundShare() const {
  return mapper_.binCount() > params_.bins_per_channel ? params_.background_share_colour
                                                        : params_.background_share;
}

asms::Ellipse MeanShift::kernelAt(double x, double y, double scale) const {
  const double k = params_.kernel_scale;
  return {x, y, std::max(k * scale * a0_, params_.min_kernel_semi_axis_px),
          std::max(k * scale * b0_, params_.min_kernel_semi_axis_px)};
}

/// Makes `pl` cover the kernel at (x, y, scale), grown by `reach` px, plus the background
/// ring; refills it (around that point) when it does not.
void MeanShift::ensureRegion(asms::BinPlane& pl, const ImageView& frame, double x, double y,
                             double scale, double reach) {
  const asms::Ellipse e = kernelAt(x, y, scale * kMaxScaleStepPerIteration);
  const double ring_x = scale * a0_ * (1.0 + 2.0 * params_.background_margin);
  const double ring_y = scale * b0_ * (1.0 + 2.0 * params_.background_margin);
  const double hx = std::max(e.a, ring_x) + 1.0, hy = std::max(e.b, ring_y) + 1.0;
  const int x0 = static_cast<int>(std::floor(x - hx)), x1 = static_cast<int>(std::ceil(x + hx));
  const int y0 = static_cast<int>(std::floor(y - hy)), y1 = static_cast<int>(std::ceil(y + hy));
  if (pl.covers(x0, y0, x1, y1) && pl.imageWidth() == frame.width) return;
  const int r = static_cast<int>(std::ceil(reach)) + kRegionSlackPx;
  fillPlane(pl, frame, x0 - r, y0 - r, x1 + r, y1 + r);
}

/// Maps [x0, x1) x [y0, y1) of `frame` (clipped) into `pl`, and counts the pixels read.
void MeanShift::fillPlane(asms::BinPlane& pl, const ImageView& frame, int x0, int y0, int x1,
                          int y1) {
  pl.fill(frame, mapper_, x0, y0, x1, y1, usesTemplate());
  pixels_mapped_ += static_cast<uint64_t>(pl.x1() - pl.x0()) * static_cast<uint64_t>(pl.y1() - pl.y0());
}

/// Steps 1-4 of section III.C from (x, y) at scale `s_start`: returns the mode and the scale
/// change h relative to s_start. `frame` is null for the backward run on the previous plane.
MeanShift::Mode MeanShift::iterate(asms::BinPlane& pl, const ImageView* frame, double x,
                                   double y, double s_start) {
  Mode c{x, y, 1.0, 0, false};
  const asms::Histogram* bg = params_.background_weighting ? &background_ : nullptr;
  for (int it = 0; it < params_.max_iter; ++it) {
    const double scale = s_start * c.h;
    if (frame != nullptr) ensureRegion(pl, *frame, c.cx, c.cy, scale, 0.0);
    const asms::Ellipse e = kernelAt(c.cx, c.cy, scale);
    if (asms::kernelHistogram(pl, e, params_.kernel, p_) <= 0.0) break;  // Eq. 10-11
    asms::binWeights(p_, q_, bg, weights_, backgroundShare());            // Eq. 14
    asms::StepSums sums =
        asms::stepSums(pl, e, scale * a0_, scale * b0_, params_.kernel, weights_);  // Eq. 15
    if (!(sums.G > 0.0) && bg != nullptr) {
      // Nothing in the candidate is more target- than background-like: fall back to the
      // paper's weights for this step rather than stopping.
      asms::binWeights(p_, q_, nullptr, weights_);
      sums = asms::stepSums(pl, e, scale * a0_, scale * b0_, params_.kernel, weights_);
    }
    double nx = 0, ny = 0, nh = 0;
    if (!asms::stepFromSums(sums, params_.scale_update, c.h, nx, ny, nh)) break;  // Eq. 16-21
    nh = std::clamp(nh, c.h / kMaxScaleStepPerIteration, c.h * kMaxScaleStepPerIteration);
    nh = std::clamp(nh, 1.0 / params_.max_scale_step, params_.max_scale_step);
    nh = std::clamp(nh, params_.min_scale / s_start, params_.max_scale / s_start);
    const double shift2 = (nx - c.cx) * (nx - c.cx) + (ny - c.cy) * (ny - c.cy);
    c.cx = nx;
    c.cy = ny;
    c.h = nh;
    c.ok = true;
    c.iterations = it + 1;
    if (shift2 <= params_.epsilon) break;  // step 4
  }
  return c;
}

MeanShift::Step MeanShift::step(const ImageView& frame, const Pose& last, bool adapt_scale) {
  double x = last.cx, y = last.cy;
  clampInside(x, y);
  Mode mode = iterate(plane_, &frame, x, y, last.s);
  if (mode.ok) {
    // The plane keeps covering the mode: the next frame's backward check runs on it.
    const double scale = last.s * mode.h;
    ensureRegion(plane_, frame, mode.cx, mode.cy, scale, 0.0);
    // A mode pushed against the border is not a better place for the target.
    if (visibleFraction(mode.cx, mode.cy, 2.0 * scale * a0_, 2.0 * scale * b0_, img_w_,
                        img_h_) < params_.min_visible_fraction) {
      mode.ok = false;
    }
  }
  if (!mode.ok) mode = Mode{last.cx, last.cy, 1.0, 0, false};
  Step st;
  st.found = mode.ok;
  st.iterations = mode.iterations;
  const double h = mode.ok && adapt_scale ? mode.h : 1.0;
  st.pose.s = std::clamp(blendScale(mode, last.s, h, st.scale_inconsistent), params_.min_scale,
                         params_.max_scale);
  st.pose.cx = mode.cx;
  st.pose.cy = mode.cy;
  clampInside(st.pose.cx, st.pose.cy);
  return st;
}

/// Steps 5-6: s = (1-gamma) s + gamma h s, unless |log h| > Theta_s and the backward run on
/// the previous frame disagrees (|log(h h_back)| > Theta_c): then the blend towards the initial
/// scale, s = (1-alpha-beta) s + alpha + beta h s with alpha = c1 / s.
double MeanShift::blendScale(const Mode& mode, double s_last, double h, bool& inconsistent) {
  inconsistent = false;
  double s_new = (1.0 - params_.gamma) * s_last + params_.gamma * h * s_last;
  if (mode.ok && std::abs(std::log(h)) > params_.theta_s) {
    const Mode back = iterate(prev_plane_, nullptr, mode.cx, mode.cy, s_last * h);
    const double h_back = back.ok ? back.h : 1.0;
    if (!back.ok || std::abs(std::log(h * h_back)) > params_.theta_c) {
      inconsistent = true;
      const double alpha = std::min(params_.c1 * (1.0 / s_last), 1.0 - params_.beta);
      s_new = (1.0 - alpha - params_.beta) * s_last + alpha * 1.0 + params_.beta * h * s_last;
    }
  }
  return s_new;
}

/// Similarity of the target ellipse at `at` with the model, and with the background.
MeanShift::Score MeanShift::score(const ImageView& frame, const Pose& at) {
  ensureRegion(plane_, frame, at.cx, at.cy, at.s, 0.0);  // an earlier start may have moved it
  return scoreOnPlane(&frame, at);
}

/// The score on the plane as it is mapped (pixels outside it are not counted); the template
/// is sampled from `frame` where the plane lacks it, not at all when `frame` is null.
MeanShift::Score MeanShift::scoreOnPlane(const ImageView* frame, const Pose& at) {
  Score sc;
  const asms::Ellipse e{at.cx, at.cy, at.s * a0_, at.s * b0_};
  if (asms::kernelHistogram(plane_, e, params_.kernel, sim_hist_) <= 0.0) return sc;
  sc.similarity = asms::bhattacharyya(sim_hist_, q_);
  sc.rho_background = asms::bhattacharyya(sim_hist_, background_);
  if (!tmpl_.empty() && params_.template_weight > 0.0 &&
      sampleAt(plane_, frame, at.cx, at.cy, at.s, tmpl_sample_)) {
    sc.correlation = asms::templateCorrelation(tmpl_, tmpl_sample_);
  }
  sc.combined = sc.similarity + params_.template_weight * sc.correlation;
  return sc;
}

void MeanShift::restartScan(ScanOrder& scan, const Pose& last) const {
  scan.restart(last.cx, last.cy, last.s * 2.0 * a0_, last.s * 2.0 * b0_, img_w_, img_h_);
}

/// One start of the wide search: its region mapped once, the mean-shift kept inside it.
MeanShift::Mode MeanShift::searchStart(const ImageView& frame, double x, double y,
                                       double scale) {
  const asms::Ellipse e = kernelAt(x, y, scale * kMaxScaleStepPerIteration);
  const double reach_x = kSearchReachBoxes * scale * 2.0 * a0_;
  const double reach_y = kSearchReachBoxes * scale * 2.0 * b0_;
  const double hx = e.a + reach_x + 1.0, hy = e.b + reach_y + 1.0;
  fillPlane(plane_, frame, static_cast<int>(std::floor(x - hx)), static_cast<int>(std::floor(y - hy)),
            static_cast<int>(std::ceil(x + hx)), static_cast<int>(std::ceil(y + hy)));
  Mode c = iterate(plane_, nullptr, x, y, scale);
  if (std::abs(c.cx - x) > reach_x || std::abs(c.cy - y) > reach_y) c.ok = false;
  return c;
}

MeanShift::Search MeanShift::searchScan(const ImageView& frame, const Pose& last,
                                        ScanOrder& scan, int starts) {
  const double bw = last.s * 2.0 * a0_, bh = last.s * 2.0 * b0_;
  Mode best;
  Score best_score{-1.0, 0.0};
  Search found;
  for (int k = 0; k < starts; ++k) {
    PointPx at{last.cx, last.cy};
    if (k > 0 && !scan.next(at)) break;
    clampInside(at.x, at.y);
    const Mode c = searchStart(frame, at.x, at.y, last.s);
    ++found.starts;
    found.iterations += c.iterations;
    if (!c.ok) continue;
    const Score sc = scoreOnPlane(nullptr, Pose{c.cx, c.cy, last.s});
    if (!best.ok || sc.combined > best_score.combined) {
      best = c;
      best_score = sc;
    }
  }
  const double reference = referenceKnown() ? reference_score_ : 1.0;
  found.found = best.ok && best_score.combined >= params_.reacquire_ratio * reference &&
                best_score.similarity >= params_.low_confidence_similarity &&
                best_score.similarity > best_score.rho_background &&
                visibleFraction(best.cx, best.cy, bw, bh, img_w_, img_h_) >=
                    params_.min_visible_fraction;
  found.similarity = found.found ? best_score.similarity : std::max(0.0, best_score.similarity);
  found.pose = found.found ? Pose{best.cx, best.cy, last.s} : last;
  clampInside(found.pose.cx, found.pose.cy);
  return found;
}

void MeanShift::learn(const ImageView& frame, const Pose& at, const Score& sc) {
  reference_score_ = !referenceKnown() ? sc.combined
                                       : (1.0 - kReferenceRate) * reference_score_ +
                                             kReferenceRate * sc.combined;
  updateBackground(frame, at);
  updateTemplate(at);
}

void MeanShift::clampInside(double& x, double& y) const {
  x = std::clamp(x, 0.5, img_w_ - 0.5);
  y = std::clamp(y, 0.5, img_h_ - 0.5);
}

Box MeanShift::boxAt(const Pose& at) const {
  const double w = std::max(at.s * 2.0 * a0_, params_.min_box_side_px);
  const double h = std::max(at.s * 2.0 * b0_, params_.min_box_side_px);
  // Clip to the image so the box is always inside it.
  double l = std::max(0.0, at.cx - 0.5 * w), r = std::min<double>(img_w_, at.cx + 0.5 * w);
  double t = std::max(0.0, at.cy - 0.5 * h), b = std::min<double>(img_h_, at.cy + 0.5 * h);
  if (r - l < 1.0) { l = std::clamp(at.cx - 0.5, 0.0, img_w_ - 1.0); r = l + 1.0; }
  if (b - t < 1.0) { t = std::clamp(at.cy - 0.5, 0.0, img_h_ - 1.0); b = t + 1.0; }
  return Box{0.5 * (l + r), 0.5 * (t + b), r - l, b - t};
}

double MeanShift::visibleAt(const Pose& at, double dx, double dy) const {
  return visibleFraction(at.cx + dx, at.cy + dy, at.s * 2.0 * a0_, at.s * 2.0 * b0_, img_w_,
                         img_h_);
}

/// Histogram of the ring around the box at `at` (the box grown by background_margin of its
/// size per side); its total weight, 0 when the ring holds no pixel of the image.
double MeanShift::ringAt(const ImageView& frame, const Pose& at, asms::Histogram& out) {
  const double w = at.s * 2.0 * a0_, h = at.s * 2.0 * b0_;
  const double mx = params_.background_margin * w, my = params_.background_margin * h;
  ensureRegion(plane_, frame, at.cx, at.cy, at.s, 0.0);
  const int ix0 = static_cast<int>(std::floor(at.cx - 0.5 * w));
  const int iy0 = static_cast<int>(std::floor(at.cy - 0.5 * h));
  const int ix1 = static_cast<int>(std::ceil(at.cx + 0.5 * w));
  const int iy1 = static_cast<int>(std::ceil(at.cy + 0.5 * h));
  const int ox0 = static_cast<int>(std::floor(at.cx - 0.5 * w - mx));
  const int oy0 = static_cast<int>(std::floor(at.cy - 0.5 * h - my));
  const int ox1 = static_cast<int>(std::ceil(at.cx + 0.5 * w + mx));
  const int oy1 = static_cast<int>(std::ceil(at.cy + 0.5 * h + my));
  return asms::ringHistogram(plane_, ox0, oy0, ox1, oy1, ix0, iy0, ix1, iy1, out);
}

void MeanShift::initBackground(const ImageView& frame, const Pose& at) {
  if (ringAt(frame, at, background_) <= 0.0) {
    // Box fills the image: no background to learn; a flat one makes the ratio neutral.
    for (int u = 0; u < background_.size(); ++u) background_.add(u, 1.0);
    background_.normalise();
  }
}

void MeanShift::updateBackground(const ImageView& frame, const Pose& at) {
  if (ringAt(frame, at, ring_) > 0.0 && params_.background_update_rate > 0.0) {
    background_.blend(ring_, params_.background_update_rate);
  }
}

/// Template window size at `scale`.
double MeanShift::templateW(double scale) const { return 2.0 * scale * a0_ + 2.0 * kTemplateMarginPx; }
double MeanShift::templateH(double scale) const { return 2.0 * scale * b0_ + 2.0 * kTemplateMarginPx; }

bool MeanShift::sampleAt(asms::BinPlane& pl, const ImageView* frame, double x, double y,
                         double scale, std::vector<double>& out) {
  const double w = templateW(scale), h = templateH(scale);
  if (asms::sampleTemplate(pl, x, y, w, h, tmpl_cols_, tmpl_rows_, out)) return true;
  if (frame == nullptr) return false;
  ensureRegion(pl, *frame, x, y, scale, 0.0);
  return asms::sampleTemplate(pl, x, y, w, h, tmpl_cols_, tmpl_rows_, out);
}

/// Template NCC at (x, y, scale); -2 when it cannot be sampled (window leaves the image).
double MeanShift::correlationAt(const ImageView& frame, double x, double y, double scale) {
  if (!sampleAt(plane_, &frame, x, y, scale, tmpl_sample_)) return -2.0;
  return asms::templateCorrelation(tmpl_, tmpl_sample_);
}

/// Hill-climbs the template correlation: steps of one template cell, then half, then 1 px, at
/// most kRefineMoves moves per step size. The histogram mode is biased where parts of the
/// target look like the background; the template puts the box back on the target's shape.
void MeanShift::refine(const ImageView& frame, Pose& at) {
  if (!params_.template_refine || tmpl_.empty() || params_.template_weight <= 0.0) return;
  double best = correlationAt(frame, at.cx, at.cy, at.s);
  if (best < kMinRefineCorrelation) return;
  const double cw = templateW(at.s) / tmpl_cols_, ch = templateH(at.s) / tmpl_rows_;
  const std::array<std::array<double, 2>, 3> steps{
      {{cw, ch}, {std::max(1.0, 0.5 * cw), std::max(1.0, 0.5 * ch)}, {1.0, 1.0}}};
  for (const auto& step : steps) {
    for (int move = 0; move < kRefineMoves; ++move) {
      double bx = at.cx, by = at.cy, bc = best + kRefineGain;
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
          if (i == 0 && j == 0) continue;
          double nx = at.cx + i * step[0], ny = at.cy + j * step[1];
          clampInside(nx, ny);
          const double c = correlationAt(frame, nx, ny, at.s);
          if (c > bc) {
            bc = c;
            bx = nx;
            by = ny;
          }
        }
      }
      if (bx == at.cx && by == at.cy) break;
      best = bc;
      at.cx = bx;
      at.cy = by;
    }
  }
}

/// Blends the template at the box into the model template.
void MeanShift::updateTemplate(const Pose& at) {
  if (tmpl_.empty() || params_.template_update_rate <= 0.0) return;
  if (!sampleAt(plane_, nullptr, at.cx, at.cy, at.s, tmpl_sample_)) return;
  double norm2 = 0.0;
  for (size_t i = 0; i < tmpl_.size(); ++i) {
    tmpl_[i] = (1.0 - params_.template_update_rate) * tmpl_[i] +
               params_.template_update_rate * tmpl_sample_[i];
    norm2 += tmpl_[i] * tmpl_[i];
  }
  if (norm2 > 0.0) {
    const double inv = 1.0 / std::sqrt(norm2);
    for (double& v : tmpl_) v *= inv;
  }
}

}  // namespace endoservo::tracking
