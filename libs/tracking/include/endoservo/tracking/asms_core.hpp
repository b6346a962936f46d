#pragma once
// The building blocks of the ASMS tracker, public so that they are unit-tested one by one
// against hand-computed values: kernel profile, bin mapping, kernel-weighted histograms
// (Eq. 9-11), Bhattacharyya coefficient (Eq. 6), weights (Eq. 14 and Vojir's background ratio)
// and the sums of one joint position/scale step (Eq. 15-21).
//
// Geometry: pixel (i, j) covers [i, i+1) x [j, j+1), its centre is (i + 0.5, j + 0.5). A pixel
// belongs to an ellipse when the normalised squared distance of its centre,
// r = (x - cx)^2 / a^2 + (y - cy)^2 / b^2, is below 1.
#include <array>
#include <cstdint>
#include <vector>

#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking::asms {

/// k(r) for r in [0, 1), 0 for r >= 1 (profiles are not normalised: constants cancel).
double kernelProfile(KernelProfile k, double r);
/// g(r) = -k'(r) on [0, 1), 0 outside; the flat profile uses g = 1 (see KernelProfile).
double kernelShadow(KernelProfile k, double r);

struct Ellipse {
  double cx = 0.0;
  double cy = 0.0;
  double a = 1.0;  ///< semi-axis along x, px
  double b = 1.0;  ///< semi-axis along y, px
};

/// Maps a pixel to its histogram bin with lookup tables (no division per pixel). Grey: bin =
/// v * bins / 256. Colour: bin = (R_bin * bins + G_bin) * bins + B_bin, whatever the byte order
/// of the format, so a BGR and an RGB frame of one scene give the same histogram. With
/// force_grey a colour pixel is reduced to its luminance Y = (77 R + 150 G + 29 B) / 256 first.
class BinMapper {
 public:
  BinMapper() = default;
  BinMapper(PixelFormat format, int bins_per_channel, bool force_grey);
  int binCount() const { return bin_count_; }
  PixelFormat format() const { return format_; }
  /// Bins of the rectangle [x0, x0+w) x [y0, y0+h) of `v` (inside the image) into `out`,
  /// row by row (w * h values).
  void mapRect(const ImageView& v, int x0, int y0, int w, int h, uint16_t* out) const;
  /// Luminance (grey value, or Y of a colour pixel) of w pixels of row y from x0.
  void lumaRow(const ImageView& v, int x0, int y, int w, uint8_t* out) const;

 private:
  PixelFormat format_ = PixelFormat::kGrey8;
  int bin_count_ = 0;
  bool to_grey_ = false;
  int r_offset_ = 0, g_offset_ = 1, b_offset_ = 2;  ///< byte of each channel in a pixel
  std::array<uint16_t, 256> lut_r_{};  ///< grey: the bin; colour: R bin * bins^2
  std::array<uint16_t, 256> lut_g_{};  ///< colour: G bin * bins
  std::array<uint16_t, 256> lut_b_{};  ///< colour: B bin
};

/// Bin indices of a rectangle of a frame (the search region), so each pixel is mapped once per
/// frame however many iterations read it. Pixels outside the rectangle count as absent (as
/// pixels outside the image do): every sum below skips them.
class BinPlane {
 public:
  /// Maps [x0, x1) x [y0, y1), clipped to the image; reuses its buffer (no allocation once
  /// it has grown to the largest region seen). With `with_luma` it also builds the integral
  /// image of the luminance (for meanLuma and the template).
  void fill(const ImageView& v, const BinMapper& mapper, int x0, int y0, int x1, int y1,
            bool with_luma = true);
  /// True when [x0, x1) x [y0, y1), clipped to the image, lies inside the mapped rectangle.
  bool covers(int x0, int y0, int x1, int y1) const;
  int x0() const { return x0_; }
  int y0() const { return y0_; }
  int x1() const { return x0_ + width_; }
  int y1() const { return y0_ + height_; }
  int imageWidth() const { return image_width_; }
  int imageHeight() const { return image_height_; }
  const uint16_t* row(int y) const {
    return bins_.data() + static_cast<size_t>(y - y0_) * static_cast<size_t>(width_) - x0_;
  }
  /// Mean luminance of the pixels of [x0, x1) x [y0, y1) (clipped to the plane) from the
  /// plane's integral image; false when nothing of it is in the plane or the plane was filled
  /// without luminance.
  bool meanLuma(int x0, int y0, int x1, int y1, double& mean) const;
  void swap(BinPlane& other) noexcept;
  /// Forgets the mapped rectangle (a new frame arrived): covers() is false until fill().
  void invalidate() { width_ = height_ = 0; }

 private:
  int x0_ = 0, y0_ = 0, width_ = 0, height_ = 0;
  int image_width_ = 0, image_height_ = 0;
  std::vector<uint16_t> bins_;
  std::vector<uint32_t> integral_;  ///< (width+1) x (height+1) sums of luminance
  std::vector<uint8_t> luma_row_;
  bool has_luma_ = false;
};

/// A coarse grey template of the target (not in the paper: histograms ignore where the grey
/// levels are, so a clip or a lead wire with the tip's grey levels scores like the tip). The
/// window (the box with some context around it) is cut into cols x rows cells (at most
/// kMaxTemplateCells per side, cells at least 1 px wide and high), each cell is the mean luminance of its pixels, and the vector is made
/// zero-mean and unit-norm, so the score is a normalised cross-correlation in [-1, 1] that
/// ignores brightness and contrast changes. Averaging cells makes it robust to pixel noise.
constexpr int kMaxTemplateCells = 16;
void templateGrid(double box_w, double box_h, int& cols, int& rows);
/// Samples the box centred at (cx, cy) of size w x h into `out` (cols * rows values, zero-mean,
/// unit-norm; all zero for a flat patch). False when a cell lies outside the plane.
bool sampleTemplate(const BinPlane& plane, double cx, double cy, double w, double h, int cols,
                    int rows, std::vector<double>& out);
/// Dot product of two sampled templates (their normalised cross-correlation).
double templateCorrelation(const std::vector<double>& a, const std::vector<double>& b);

/// A histogram that remembers which bins are non-zero, so that clearing it, normalising it and
/// the Bhattacharyya sum cost the number of occupied bins, not bins^3.
class Histogram {
 public:
  explicit Histogram(int bins = 0) { resize(bins); }
  void resize(int bins);
  void clear();
  void add(int bin, double w) {
    if (values_[bin] == 0.0) touched_.push_back(bin);
    values_[bin] += w;
  }
  /// Divides by the sum (Eq. 11's C_h); returns the sum before (0 leaves it unchanged).
  double normalise();
  /// this = (1 - rate) this + rate other (both normalised).
  void blend(const Histogram& other, double rate);
  double operator[](int bin) const { return values_[bin]; }
  int size() const { return static_cast<int>(values_.size()); }
  const std::vector<int>& touched() const { return touched_; }

 private:
  std::vector<double> values_;
  std::vector<int> touched_;
};

/// Eq. 9 / 10-11: kernel-weighted histogram of the pixels of `e` present in `plane`,
/// normalised. Returns the kernel mass sum_i k(r_i) before normalisation (0: no pixel).
double kernelHistogram(const BinPlane& plane, const Ellipse& e, KernelProfile profile,
                       Histogram& out);
/// Unweighted histogram of the pixels of [ox0, ox1) x [oy0, oy1) that are not inside
/// [ix0, ix1) x [iy0, iy1) (the background ring), normalised. Returns the pixel count.
double ringHistogram(const BinPlane& plane, int ox0, int oy0, int ox1, int oy1, int ix0,
                     int iy0, int ix1, int iy1, Histogram& out);
/// Eq. 6: sum_u sqrt(p_u q_u) (over p's occupied bins).
double bhattacharyya(const Histogram& p, const Histogram& q);

/// Weight of each occupied bin u of the candidate p, written to w[u] (w must have p.size()
/// entries; other entries are left as they are):
///   background == nullptr: Eq. 14, w_u = sqrt(q_u / p_u);
///   otherwise (Vojir's background ratio): w_u = max(0, sqrt(q_u/p_u) / rho(p,q)
///                                                  - sqrt(b_u/p_u) / rho(p,b)),
///   blended with Eq. 14 as share * (background ratio) + (1 - share) * (Eq. 14).
void binWeights(const Histogram& p, const Histogram& q, const Histogram* background,
                std::vector<double>& w, double background_share = 1.0);

/// Sums over the pixels of the kernel ellipse for one joint step (Eq. 15-21).
struct StepSums {
  double G = 0.0;       ///< Eq. 15: sum w_i g(r_i)
  double wgx = 0.0;     ///< sum x_i w_i g(r_i) (pixel centres)
  double wgy = 0.0;
  double wk = 0.0;      ///< sum w_i k(r_i)
  double wgr = 0.0;     ///< sum w_i g(r_i) r_i (Eq. 19's distance term, r relative to kernel)
  double w = 0.0;       ///< sum w_i
  double wr_target = 0.0;  ///< sum w_i r_i^t, r^t relative to the target ellipse
  int pixels = 0;       ///< pixels of the ellipse present in the plane
};
/// `weights` indexed by bin; `target_a`, `target_b` are the target ellipse's semi-axes at the
/// current scale (for wr_target).
StepSums stepSums(const BinPlane& plane, const Ellipse& kernel, double target_a, double target_b,
                  KernelProfile profile, const std::vector<double>& weights);

/// Eq. 16/20: the new centre is the weighted mean sum x w g / G (y0 + m_k).
/// Eq. 21 (+ Eq. 19's distance term): h1 = h0 (1 - wk/G + wgr/G) for ScaleUpdate::kPaper;
/// h1 = h0 sqrt(2 wr_target / w) for ScaleUpdate::kMoment. Returns false when G or w is not
/// positive (no target-like pixel: the step is undefined).
bool stepFromSums(const StepSums& s, ScaleUpdate update, double h0, double& cx, double& cy,
                  double& h1);

}  // namespace endoservo::tracking::asms
