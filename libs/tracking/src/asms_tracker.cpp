// The ASMS tracker: the paper's per-frame algorithm (section III.C) on top of asms_core, plus
// the robustness additions documented in TrackerParams.
#include "endoservo/tracking/asms_tracker.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "endoservo/tracking/asms_core.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "marker.hpp"
#include "wire_tip.hpp"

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
// Displacements shorter than kMinPredictionPx, or than this share of the kernel's shorter
// semi-axis, are not worth a second, predicted start.
constexpr double kMinPredictionPx = 1.0;
constexpr double kPredictionShare = 0.25;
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
// Update rate of the reference similarity (running mean over confidently tracked frames):
// slow enough that a few bad frames do not lower the bar, fast enough to follow lighting.
constexpr double kReferenceRate = 0.05;
// Marker centring: the window around each start is this share of the box's larger side (half
// side), and never less than this many marker spreads, so the blob is inside it after the
// motion of a frame.
constexpr double kMarkerWindowShare = 0.6;
constexpr double kMarkerWindowSpreads = 3.0;
// A fix weaker than this (contrast share times pixel share, see marker.hpp) is low confidence:
// a blurred, half-hidden or half-left marker. A jump found by the wide search needs a little
// less than that (a fast push blurs the marker to about half its contrast) but is reported
// low confidence for its frame.
constexpr double kMarkerLowStrength = 0.5;
constexpr double kMarkerJumpStrength = 0.45;
// The predicted start replaces the mean-shift start only when its blob is this much stronger.
constexpr double kMarkerStartGain = 0.1;
// A fix with less than this share of the marker's contrast is checked by the wide search: a
// sharp marker keeps ~1, the shaft alone on a bare background has ~0.65 (config/sim.yaml's
// wire 85 and coil 40 on 170), a blurred marker ~0.5.
constexpr double kMarkerDoubtContrastShare = 0.9;
// Two fixes closer than this many marker spreads are the same blob.
constexpr double kMarkerSameBlobSpreads = 2.0;
// A blob elsewhere with this much more contrast than a doubtful fix is the marker.
constexpr double kMarkerDarkerGain = 1.15;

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
  double reference_score = -10.0;  // below -2: not known yet (set by the first update)
  bool referenceKnown() const { return reference_score > -2.0; }

  // Coarse grey template (cols x rows cells), zero-mean unit-norm; empty when unavailable.
  std::vector<double> tmpl, tmpl_sample;
  int tmpl_cols = 1, tmpl_rows = 1;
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
    double rho_background = 0;  // rho(p_target, background): re-acquisition must beat it
    double correlation = 0;  // template NCC
    double combined = 0;     // similarity + template_weight * correlation: ranks candidates
  };

  /// The share of Vojir's background-ratio weights for the frames being tracked: a colour
  /// histogram tells target from background on its own, a grey one less (see the README's
  /// ablation).
  double backgroundShare() const {
    return mapper.binCount() > params.bins_per_channel ? params.background_share_colour
                                                        : params.background_share;
  }
  /// The template needs the luminance integral image; without it the planes skip building it.
  bool usesTemplate() const { return params.template_weight > 0.0 || params.template_refine; }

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
    pl.fill(frame, mapper, x0 - r, y0 - r, x1 + r, y1 + r, usesTemplate());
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
      asms::binWeights(p, q, bg, weights, backgroundShare());              // Eq. 14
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
    if (!tmpl.empty() && params.template_weight > 0.0 &&
        sampleAt(pl, &frame, x, y, scale, tmpl_sample)) {
      sc.correlation = asms::templateCorrelation(tmpl, tmpl_sample);
    }
    sc.combined = sc.similarity + params.template_weight * sc.correlation;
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
      if (!best.ok || (sc.combined > best_score.combined + gain && sc.combined >= floor)) {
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

  // ---- marker centring (marker.hpp) --------------------------------------------------------
  marker::MarkerModel marker_model;
  bool marker_mode = false;
  double markerWindowPx() const {
    return std::max(kMarkerWindowShare * s * 2.0 * std::max(a0, b0),
                    kMarkerWindowSpreads * marker_model.spread_px);
  }
  /// Centres on the marker from the box centre (x, y); returns the fix in box-centre terms.
  marker::MarkerFix markerFrom(const ImageView& frame, double x, double y, double radius) const {
    marker::MarkerFix f = marker::centre(frame, marker_model, x - s * marker_model.offset_x,
                                         y - s * marker_model.offset_y, radius);
    f.x += s * marker_model.offset_x;
    f.y += s * marker_model.offset_y;
    return f;
  }
  marker::MarkerFix markerSearch(const ImageView& frame, double x, double y, double radius) const {
    marker::MarkerFix f = marker::search(frame, marker_model, x - s * marker_model.offset_x,
                                         y - s * marker_model.offset_y, radius, markerWindowPx());
    f.x += s * marker_model.offset_x;
    f.y += s * marker_model.offset_y;
    return f;
  }

  TrackResult track(const ImageView& frame);
  TrackResult searchAfterLoss(const ImageView& frame);
  void updateBackground(const ImageView& frame);

  /// Template window size at `scale`.
  double templateW(double scale) const {
    return 2.0 * scale * a0 + 2.0 * kTemplateMarginPx;
  }
  double templateH(double scale) const {
    return 2.0 * scale * b0 + 2.0 * kTemplateMarginPx;
  }
  bool sampleAt(asms::BinPlane& pl, const ImageView* frame, double x, double y, double scale,
                std::vector<double>& out) {
    const double w = templateW(scale), h = templateH(scale);
    if (asms::sampleTemplate(pl, x, y, w, h, tmpl_cols, tmpl_rows, out)) return true;
    if (frame == nullptr) return false;
    ensureRegion(pl, *frame, x, y, scale, 0.0);
    return asms::sampleTemplate(pl, x, y, w, h, tmpl_cols, tmpl_rows, out);
  }
  /// Template NCC at (x, y, scale); -2 when it cannot be sampled (window leaves the image).
  double correlationAt(const ImageView& frame, double x, double y, double scale) {
    if (!sampleAt(plane, &frame, x, y, scale, tmpl_sample)) return -2.0;
    return asms::templateCorrelation(tmpl, tmpl_sample);
  }

  /// Hill-climbs the template correlation from (x, y): steps of one template cell, then half,
  /// then 1 px, at most kRefineMoves moves per step size. The histogram mode is biased where
  /// parts of the target look like the background; the template puts the box back on the
  /// target's shape.
  void refineByTemplate(const ImageView& frame, double& x, double& y, double scale) {
    if (tmpl.empty() || params.template_weight <= 0.0) return;
    double best = correlationAt(frame, x, y, scale);
    if (best < kMinRefineCorrelation) return;
    const double cw = templateW(scale) / tmpl_cols, ch = templateH(scale) / tmpl_rows;
    const std::array<std::array<double, 2>, 3> steps{
        {{cw, ch}, {std::max(1.0, 0.5 * cw), std::max(1.0, 0.5 * ch)}, {1.0, 1.0}}};
    for (const auto& step : steps) {
      for (int move = 0; move < kRefineMoves; ++move) {
        double bx = x, by = y, bc = best + kRefineGain;
        for (int j = -1; j <= 1; ++j) {
          for (int i = -1; i <= 1; ++i) {
            if (i == 0 && j == 0) continue;
            double nx = x + i * step[0], ny = y + j * step[1];
            clampInside(nx, ny);
            const double c = correlationAt(frame, nx, ny, scale);
            if (c > bc) {
              bc = c;
              bx = nx;
              by = ny;
            }
          }
        }
        if (bx == x && by == y) break;
        best = bc;
        x = bx;
        y = by;
      }
    }
  }

  // ---- tip search (wire_tip.hpp): the free end of a wire without a marker ---------------
  bool tip_mode = false;
  wire_tip::TipModel tip_model;
  double shaft_dx = 0.0, shaft_dy = 0.0;  // unit vector from the tip towards the shaft side
  double axis_dx = 0.0, axis_dy = 0.0;    // local wire direction at the tip, towards the shaft

  /// At init: does the wire enter the box from one side and end inside it?
  void detectTip(const ImageView& frame, double bw, double bh) {
    tip_mode = false;
    if (!params.tip_search) return;
    tip_model = wire_tip::detect(frame, Box{cx, cy, bw, bh}, params.background_margin);
    tip_mode = tip_model.present;
    shaft_dx = tip_model.exit_dx;
    shaft_dy = tip_model.exit_dy;
    axis_dx = tip_model.axis_dx;
    axis_dy = tip_model.axis_dy;
  }
  /// Each frame in tip mode: the free end around the box centre (x, y) predicted by the
  /// motion, no farther than the motion allows; moves the box there when found.
  wire_tip::TipFix followTip(const ImageView& frame, double x, double y) {
    const double side = 2.0 * s * std::max(a0, b0);
    const double jump = params.tip_search_length * side + std::hypot(vx, vy);
    // The predicted tip: the box centre less the offset turned with last frame's wire axis.
    double bx = 0.0, by = 0.0;
    wire_tip::boxCentre(0.0, 0.0, axis_dx, axis_dy, tip_model.offset_along,
                        tip_model.offset_across, s, bx, by);
    const wire_tip::TipFix f = wire_tip::follow(frame, tip_model, x - bx, y - by, shaft_dx,
                                                shaft_dy, 0.5 * side + jump, jump);
    if (f.found) {
      wire_tip::boxCentre(f.x, f.y, f.axis_dx, f.axis_dy, tip_model.offset_along,
                          tip_model.offset_across, s, cx, cy);
      clampInside(cx, cy);
      shaft_dx = f.exit_dx;
      shaft_dy = f.exit_dy;
      axis_dx = f.axis_dx;
      axis_dy = f.axis_dy;
    }
    return f;
  }

  /// Blends the template at the current box into the model template (on confident frames).
  void updateTemplate() {
    if (tmpl.empty() || params.template_update_rate <= 0.0) return;
    if (!sampleAt(plane, nullptr, cx, cy, s, tmpl_sample)) return;
    double norm2 = 0.0;
    for (size_t i = 0; i < tmpl.size(); ++i) {
      tmpl[i] = (1.0 - params.template_update_rate) * tmpl[i] +
                params.template_update_rate * tmpl_sample[i];
      norm2 += tmpl[i] * tmpl[i];
    }
    if (norm2 > 0.0) {
      const double inv = 1.0 / std::sqrt(norm2);
      for (double& v : tmpl) v *= inv;
    }
  }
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
  asms::templateGrid(m.templateW(1.0), m.templateH(1.0), m.tmpl_cols, m.tmpl_rows);
  m.tmpl.clear();
  m.reference_score = -10.0;
  if (!m.usesTemplate() || !m.sampleAt(m.plane, &frame, m.cx, m.cy, 1.0, m.tmpl)) {
    m.tmpl.clear();  // box touches the border: rank by the histogram alone
  }
  m.marker_model = m.params.marker_centring
                       ? marker::detect(frame, Box{m.cx, m.cy, box.width, box.height},
                                        m.params.background_margin)
                       : marker::MarkerModel{};
  m.marker_mode = m.marker_model.present;
  // A marker is the tip: no walk along the wire is needed where one is seen.
  if (!m.marker_mode) m.detectTip(frame, box.width, box.height);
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
  // In tip mode the walk along the wire follows pushes, and a restart would land on any piece
  // of wire (every piece scores like the tip): neither prediction nor restarts there.
  // A displacement well inside the kernel is within the plain start's basin: a second start
  // only costs time there.
  const asms::Ellipse k0 = kernelAt(cx, cy, s_prev);
  const bool predict = params.motion_prediction && !tip_mode &&
                       std::hypot(vx, vy) >= std::max(kMinPredictionPx,
                                                      kPredictionShare * std::min(k0.a, k0.b));
  // One bin plane for both starts, so they do not refill it in turn.
  ensureRegion(plane, frame, cx, cy, s_prev, predict ? std::max(std::abs(vx), std::abs(vy)) : 0.0);
  bestOf(frame, first, predict ? 2 : 1, s_prev, best, best_score, kRestartGain, 0.0);
  if (best_score.similarity < 0.0) best = Converged{cx, cy, 1.0, 0, false};
  int iterations = best.iterations;

  const double reference = referenceKnown() ? reference_score : best_score.combined;
  if (params.multi_start && !tip_mode && best_score.combined < params.restart_ratio * reference) {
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

  // Steps 5-6: scale blending with the forward-backward check. In tip mode the scale is kept:
  // the wire runs on out of the box, so the target always looks larger than its box to the
  // scale estimate, which would grow the box along the shaft and fail the check every frame.
  double h = best.ok && !tip_mode && !marker_mode ? best.h : 1.0;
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
  // Tip search from the constant-velocity prediction: the mean-shift mode slides along the
  // shaft, where every piece of wire scores like the tip.
  wire_tip::TipFix tip_fix;
  if (tip_mode) tip_fix = followTip(frame, x_prev + vx, y_prev + vy);
  if (params.template_refine) refineByTemplate(frame, cx, cy, s);
  // Marker centring: from the mean-shift mode and from the constant-velocity prediction; when
  // neither window holds the marker (it jumped), a wide search around the prediction.
  marker::MarkerFix fix;
  bool marker_jumped = false;
  if (marker_mode) {
    const double r = markerWindowPx();
    fix = markerFrom(frame, cx, cy, r);
    // The predicted start is worth a second centring only where it is not the same window.
    if (std::hypot(x_prev + vx - cx, y_prev + vy - cy) > kMinPredictionPx + 0.25 * r) {
      const marker::MarkerFix predicted = markerFrom(frame, x_prev + vx, y_prev + vy, r);
      if (predicted.found &&
          (!fix.found || predicted.strength > fix.strength + kMarkerStartGain)) {
        fix = predicted;
      }
    }
    // A fix well below the marker's contrast may be the shaft left behind after a jump (on a
    // bare background the shaft alone has 2/3 of the marker's contrast): look wider too.
    const bool weak = !fix.found || fix.strength < kMarkerLowStrength;
    const bool doubtful = fix.found && fix.contrast < kMarkerDoubtContrastShare * marker_model.contrast;
    if ((weak || doubtful) && params.reacquire) {
      const marker::MarkerFix wide =
          markerSearch(frame, x_prev + vx, y_prev + vy,
                       params.reacquire_radius * s * 2.0 * std::max(a0, b0));
      // Found elsewhere, not the same blob centred better: a jump, low confidence this frame.
      const bool elsewhere = !fix.found || std::hypot(wide.x - fix.x, wide.y - fix.y) >
                                               kMarkerSameBlobSpreads * marker_model.spread_px;
      const bool stronger = !fix.found || wide.strength > fix.strength + kMarkerStartGain;
      // A clearly darker blob elsewhere is the marker, and the doubtful fix was the shaft
      // (whose many pixels give it a strength like a blurred marker's).
      const bool darker = doubtful && elsewhere && wide.contrast > kMarkerDarkerGain * fix.contrast;
      if (wide.found && wide.strength >= kMarkerJumpStrength && (stronger || darker)) {
        marker_jumped = elsewhere;
        fix = wide;
      }
    }
    if (fix.found) {
      cx = fix.x;
      cy = fix.y;
      clampInside(cx, cy);
    }
  }

  const Score final_score = score(plane, frame, cx, cy, s);
  const double w = s * 2.0 * a0, hh = s * 2.0 * b0;
  const double vis = visibleFraction(cx, cy, w, hh, img_w, img_h);
  const double nvx = cx - x_prev, nvy = cy - y_prev;
  // Leaving: the box is at the border and the motion carries its prediction out.
  const bool leaving = vis < 1.0 && visibleFraction(cx + nvx, cy + nvy, w, hh, img_w, img_h) <
                                        params.min_visible_fraction;
  TrackStatus status = TrackStatus::kTracking;
  if (marker_mode) {
    // The marker says where the tip is, and how sure that is: the histogram's similarity of a
    // box mostly background is high wherever the background looks alike.
    if (!fix.found || vis < params.min_visible_fraction || leaving) {
      status = TrackStatus::kLost;
    } else if (fix.strength < kMarkerLowStrength || marker_jumped) {
      status = TrackStatus::kLowConfidence;
    }
  } else if (tip_mode && (!tip_fix.found || vis < params.min_visible_fraction || leaving)) {
    status = TrackStatus::kLost;
  } else if (tip_mode) {
    if (tip_fix.clamped || tip_fix.strength < kMarkerLowStrength ||
        final_score.similarity < params.low_confidence_similarity) {
      status = TrackStatus::kLowConfidence;
    }
  } else if (!best.ok || final_score.similarity < params.lost_similarity ||
             vis < params.min_visible_fraction || leaving) {
    status = TrackStatus::kLost;
  } else if (final_score.similarity < params.low_confidence_similarity ||
             (scale_inconsistent && !tip_mode)) {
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
      reference_score = !referenceKnown() ? final_score.combined
                                          : (1.0 - kReferenceRate) * reference_score +
                                                kReferenceRate * final_score.combined;
      updateBackground(frame);
      updateTemplate();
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
  if (marker_mode) {
    // The marker near the last trusted place, in a window growing each frame.
    const marker::MarkerFix f = markerSearch(frame, cx, cy, radius * std::max(bw, bh));
    if (!f.found || f.strength < kMarkerJumpStrength) {
      ++frames_lost;
      return makeResult(score(plane, frame, cx, cy, s).similarity, TrackStatus::kLost, 0);
    }
    lost = false;
    frames_lost = 0;
    cx = f.x;
    cy = f.y;
    clampInside(cx, cy);
    vx = vy = 0.0;
    return makeResult(score(plane, frame, cx, cy, s).similarity, TrackStatus::kTracking, 0);
  }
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
      if (!best.ok || sc.combined > best_score.combined) {
        best = c;
        best_score = sc;
      }
    }
  }
  const double reference = referenceKnown() ? reference_score : 1.0;
  const bool found = best.ok && best_score.combined >= params.reacquire_ratio * reference &&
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
