#pragma once
// The target's histogram model and the scale-adaptive mean-shift on it: the paper's section
// III.C (steps 1-6), the background histogram, the optional coarse grey template and the grid
// search after a loss. Every locator (locator.hpp) starts from this search's mode; the
// histogram locator is it alone.
//
// Only the search region is read: the bin planes cover the kernel and the background ring
// around the target, and the frame before is kept for the backward scale check.
#include <vector>

#include <cstdint>

#include "endoservo/tracking/asms_core.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "scan_order.hpp"

namespace endoservo::tracking {

/// Where the box is: centre (px) and scale relative to the init box.
struct Pose {
  double cx = 0.0;
  double cy = 0.0;
  double s = 1.0;
};

/// Share of the box (w x h px, centred at cx, cy) inside an img_w x img_h image.
double visibleFraction(double cx, double cy, double w, double h, int img_w, int img_h);

class MeanShift {
 public:
  /// How well the target ellipse at a pose matches the model.
  struct Score {
    double similarity = 0;      ///< rho(p_target, q)
    double rho_background = 0;  ///< rho(p_target, background): re-acquisition must beat it
    double correlation = 0;     ///< template NCC (0 without the template)
    double combined = 0;        ///< similarity + template_weight * correlation: ranks modes
  };
  /// One frame's mean-shift from the last pose, with the scale blending of III.C.
  struct Step {
    Pose pose;                        ///< the mode (the last pose when none), scale blended
    bool found = false;               ///< a mode with enough of its box inside the image
    bool scale_inconsistent = false;  ///< the forward-backward scale check failed
    int iterations = 0;
  };
  /// Best mode of the wide search after a loss, and whether it is the target again.
  struct Search {
    bool found = false;
    Pose pose;
    double similarity = 0;
    int iterations = 0;
    int starts = 0;  ///< mean-shift starts (or marker windows) searched this frame
  };

  explicit MeanShift(const TrackerParams& params) : params_(params) {}

  /// Builds the model (Eq. 9), the background and the template from `box` (its centre inside
  /// the image) on `frame`; false when the box holds no pixel centre (no model).
  bool init(const ImageView& frame, const Box& box);
  /// Forgets this frame's region (the plane holds the frame before last) / keeps it as the
  /// previous frame for the next backward check.
  void beginFrame() { plane_.invalidate(); }
  void endFrame() { prev_plane_.swap(plane_); }

  /// Steps 1-6 from `last`. Without `adapt_scale` the scale is kept (h = 1): a marker or a
  /// wire running on out of the box always looks larger than its box to the scale estimate.
  Step step(const ImageView& frame, const Pose& last, bool adapt_scale);
  Score score(const ImageView& frame, const Pose& at);
  /// One frame of the wide search after a loss: a start at `last`, then the next `starts - 1`
  /// centres of `scan` (a grid of one box size over the image, nearest `last` first, carried
  /// on from frame to frame). Each start reads its kernel's region once (the kernel plus half
  /// a box of reach: its mode stays in it), so a frame reads at most `starts` such regions.
  /// The best mode is the target again when it scores reacquire_ratio of the reference, is at
  /// least of low confidence's similarity, more target- than background-like, and inside the
  /// image.
  Search searchScan(const ImageView& frame, const Pose& last, ScanOrder& scan, int starts);
  /// Restarts `scan` around `last`: the grid of one box size at its scale over the image.
  void restartScan(ScanOrder& scan, const Pose& last) const;
  /// Moves (x, y) to the nearby maximum of the template correlation (template_refine).
  void refine(const ImageView& frame, Pose& at);
  /// On a confidently tracked frame: the reference score, the background and the template
  /// follow the target.
  void learn(const ImageView& frame, const Pose& at, const Score& score);

  void clampInside(double& x, double& y) const;
  /// The box at `at`, clipped to the image and at least min_box_side_px (and 1 px) wide.
  Box boxAt(const Pose& at) const;
  /// Share of the box at `at`, moved by (dx, dy) px, inside the image.
  double visibleAt(const Pose& at, double dx = 0.0, double dy = 0.0) const;
  /// Half the init box's width and height, px (the target ellipse's semi-axes at scale 1).
  double a0() const { return a0_; }
  double b0() const { return b0_; }
  /// Pixels mapped into the bin planes since init (what the search has read of the frames).
  uint64_t pixelsMapped() const { return pixels_mapped_; }
  int imageWidth() const { return img_w_; }
  int imageHeight() const { return img_h_; }
  PixelFormat format() const { return format_; }

 private:
  struct Mode {
    double cx = 0, cy = 0, h = 1;  ///< centre (px), scale change relative to the start
    int iterations = 0;
    bool ok = false;
  };

  double backgroundShare() const;
  bool usesTemplate() const { return params_.template_weight > 0.0 || params_.template_refine; }
  asms::Ellipse kernelAt(double x, double y, double scale) const;
  void ensureRegion(asms::BinPlane& pl, const ImageView& frame, double x, double y,
                    double scale, double reach);
  void fillPlane(asms::BinPlane& pl, const ImageView& frame, int x0, int y0, int x1, int y1);
  Mode searchStart(const ImageView& frame, double x, double y, double scale);
  Score scoreOnPlane(const ImageView* frame, const Pose& at);
  Mode iterate(asms::BinPlane& pl, const ImageView* frame, double x, double y, double s_start);
  double blendScale(const Mode& mode, double s_last, double h, bool& inconsistent);
  double ringAt(const ImageView& frame, const Pose& at, asms::Histogram& out);
  void initBackground(const ImageView& frame, const Pose& at);
  void updateBackground(const ImageView& frame, const Pose& at);
  double templateW(double scale) const;
  double templateH(double scale) const;
  bool sampleAt(asms::BinPlane& pl, const ImageView* frame, double x, double y, double scale,
                std::vector<double>& out);
  double correlationAt(const ImageView& frame, double x, double y, double scale);
  void updateTemplate(const Pose& at);
  bool referenceKnown() const { return reference_score_ > -2.0; }

  TrackerParams params_;
  int img_w_ = 0, img_h_ = 0;
  PixelFormat format_ = PixelFormat::kGrey8;
  asms::BinMapper mapper_;
  asms::Histogram q_;           ///< Eq. 9, fixed from init (the paper does not update it)
  asms::Histogram background_;  ///< ring around the target
  double a0_ = 1, b0_ = 1;
  /// Running mean of the combined score on confidently tracked frames; below -2: not known yet
  /// (colour histograms score lower than grey ones, so a fixed level would not fit both).
  double reference_score_ = -10.0;
  /// Coarse grey template (cols x rows cells), zero-mean unit-norm; empty when unused.
  std::vector<double> tmpl_, tmpl_sample_;
  int tmpl_cols_ = 1, tmpl_rows_ = 1;
  uint64_t pixels_mapped_ = 0;
  // Scratch, reused every frame (no allocation once grown).
  asms::BinPlane plane_, prev_plane_;
  asms::Histogram p_, ring_, sim_hist_;
  std::vector<double> weights_;
};

}  // namespace endoservo::tracking
