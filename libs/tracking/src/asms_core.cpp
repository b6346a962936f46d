#include "endoservo/tracking/asms_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace endoservo::tracking::asms {

double kernelProfile(KernelProfile k, double r) {
  if (r < 0.0 || r >= 1.0) return 0.0;
  switch (k) {
    case KernelProfile::kEpanechnikov: return 1.0 - r;
    case KernelProfile::kUniform: return 1.0;
    case KernelProfile::kBiweight: return (1.0 - r) * (1.0 - r);
  }
  return 0.0;
}

double kernelShadow(KernelProfile k, double r) {
  if (r < 0.0 || r >= 1.0) return 0.0;
  switch (k) {
    case KernelProfile::kEpanechnikov: return 1.0;
    case KernelProfile::kUniform: return 1.0;
    case KernelProfile::kBiweight: return 2.0 * (1.0 - r);
  }
  return 0.0;
}

// ---- bins ------------------------------------------------------------------------------

BinMapper::BinMapper(PixelFormat format, int bins_per_channel, bool force_grey)
    : format_(format), to_grey_(force_grey && isColour(format)) {
  const bool colour = isColour(format) && !to_grey_;
  bin_count_ = colour ? bins_per_channel * bins_per_channel * bins_per_channel : bins_per_channel;
  switch (format) {
    case PixelFormat::kRgb8:
    case PixelFormat::kRgba8: r_offset_ = 0; g_offset_ = 1; b_offset_ = 2; break;
    case PixelFormat::kBgr8:
    case PixelFormat::kBgra8: r_offset_ = 2; g_offset_ = 1; b_offset_ = 0; break;
    case PixelFormat::kGrey8: break;
  }
  for (int v = 0; v < 256; ++v) {
    const int bin = v * bins_per_channel / 256;
    if (colour) {
      lut_r_[v] = static_cast<uint16_t>(bin * bins_per_channel * bins_per_channel);
      lut_g_[v] = static_cast<uint16_t>(bin * bins_per_channel);
      lut_b_[v] = static_cast<uint16_t>(bin);
    } else {
      lut_r_[v] = static_cast<uint16_t>(bin);
    }
  }
}

void BinMapper::mapRect(const ImageView& v, int x0, int y0, int w, int h, uint16_t* out) const {
  const int bpp = bytesPerPixel(v.format);
  for (int y = y0; y < y0 + h; ++y) {
    const uint8_t* src = v.data + static_cast<size_t>(y) * v.stride_bytes +
                         static_cast<size_t>(x0) * static_cast<size_t>(bpp);
    if (format_ == PixelFormat::kGrey8) {
      for (int x = 0; x < w; ++x) out[x] = lut_r_[src[x]];
    } else if (to_grey_) {
      for (int x = 0; x < w; ++x, src += bpp) {
        const int lum = (77 * src[r_offset_] + 150 * src[g_offset_] + 29 * src[b_offset_]) >> 8;
        out[x] = lut_r_[lum];
      }
    } else {
      for (int x = 0; x < w; ++x, src += bpp) {
        out[x] = static_cast<uint16_t>(lut_r_[src[r_offset_]] + lut_g_[src[g_offset_]] +
                                       lut_b_[src[b_offset_]]);
      }
    }
    out += w;
  }
}

void BinMapper::lumaRow(const ImageView& v, int x0, int y, int w, uint8_t* out) const {
  const int bpp = bytesPerPixel(v.format);
  const uint8_t* src = v.data + static_cast<size_t>(y) * v.stride_bytes +
                       static_cast<size_t>(x0) * static_cast<size_t>(bpp);
  if (v.format == PixelFormat::kGrey8) {
    for (int x = 0; x < w; ++x) out[x] = src[x];
    return;
  }
  for (int x = 0; x < w; ++x, src += bpp) {
    out[x] = static_cast<uint8_t>(
        (77 * src[r_offset_] + 150 * src[g_offset_] + 29 * src[b_offset_]) >> 8);
  }
}

void BinPlane::fill(const ImageView& v, const BinMapper& mapper, int x0, int y0, int x1,
                    int y1, bool with_luma) {
  has_luma_ = false;
  image_width_ = v.width;
  image_height_ = v.height;
  x0_ = std::clamp(x0, 0, v.width);
  y0_ = std::clamp(y0, 0, v.height);
  width_ = std::clamp(x1, 0, v.width) - x0_;
  height_ = std::clamp(y1, 0, v.height) - y0_;
  if (width_ <= 0 || height_ <= 0) {
    width_ = height_ = 0;
    return;
  }
  const size_t n = static_cast<size_t>(width_) * static_cast<size_t>(height_);
  if (bins_.size() < n) bins_.resize(n);
  mapper.mapRect(v, x0_, y0_, width_, height_, bins_.data());
  if (!with_luma) return;
  has_luma_ = true;
  // Integral image of the luminance, for the cell means of the template.
  const size_t iw = static_cast<size_t>(width_) + 1;
  const size_t in = iw * (static_cast<size_t>(height_) + 1);
  if (integral_.size() < in) integral_.resize(in);
  if (luma_row_.size() < static_cast<size_t>(width_)) luma_row_.resize(static_cast<size_t>(width_));
  std::fill(integral_.begin(), integral_.begin() + static_cast<std::ptrdiff_t>(iw), 0u);
  for (int y = 0; y < height_; ++y) {
    mapper.lumaRow(v, x0_, y0_ + y, width_, luma_row_.data());
    uint32_t* prev = integral_.data() + static_cast<size_t>(y) * iw;
    uint32_t* cur = prev + iw;
    cur[0] = 0;
    uint32_t row_sum = 0;
    for (int x = 0; x < width_; ++x) {
      row_sum += luma_row_[static_cast<size_t>(x)];
      cur[x + 1] = prev[x + 1] + row_sum;
    }
  }
}

bool BinPlane::meanLuma(int x0, int y0, int x1, int y1, double& mean) const {
  if (!has_luma_) return false;
  x0 = std::max(x0, x0_);
  y0 = std::max(y0, y0_);
  x1 = std::min(x1, x0_ + width_);
  y1 = std::min(y1, y0_ + height_);
  if (x1 <= x0 || y1 <= y0) return false;
  const size_t iw = static_cast<size_t>(width_) + 1;
  auto at = [&](int x, int y) {
    return static_cast<double>(
        integral_[static_cast<size_t>(y - y0_) * iw + static_cast<size_t>(x - x0_)]);
  };
  mean = (at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)) /
         (static_cast<double>(x1 - x0) * static_cast<double>(y1 - y0));
  return true;
}

bool BinPlane::covers(int x0, int y0, int x1, int y1) const {
  if (width_ <= 0 || height_ <= 0) return false;
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, image_width_);
  y1 = std::min(y1, image_height_);
  if (x1 <= x0 || y1 <= y0) return true;  // nothing of it is in the image
  return x0 >= x0_ && y0 >= y0_ && x1 <= x0_ + width_ && y1 <= y0_ + height_;
}

void BinPlane::swap(BinPlane& o) noexcept {
  std::swap(x0_, o.x0_);
  std::swap(y0_, o.y0_);
  std::swap(width_, o.width_);
  std::swap(height_, o.height_);
  std::swap(image_width_, o.image_width_);
  std::swap(image_height_, o.image_height_);
  bins_.swap(o.bins_);
  integral_.swap(o.integral_);
  std::swap(has_luma_, o.has_luma_);
}

void templateGrid(double box_w, double box_h, int& cols, int& rows) {
  // Cells of at least 1 px, at most kMaxTemplateCells per side: a 4 px wide wire keeps 1 px
  // columns across its width (cells need not be square).
  cols = std::clamp(static_cast<int>(std::lround(box_w)), 1, kMaxTemplateCells);
  rows = std::clamp(static_cast<int>(std::lround(box_h)), 1, kMaxTemplateCells);
}

bool sampleTemplate(const BinPlane& plane, double cx, double cy, double w, double h, int cols,
                    int rows, std::vector<double>& out) {
  out.resize(static_cast<size_t>(cols) * static_cast<size_t>(rows));
  const double left = cx - 0.5 * w, top = cy - 0.5 * h;
  const double cw = w / cols, ch = h / rows;
  double sum = 0.0;
  size_t k = 0;
  for (int j = 0; j < rows; ++j) {
    const int y0 = static_cast<int>(std::lround(top + j * ch));
    const int y1 = std::max(y0 + 1, static_cast<int>(std::lround(top + (j + 1) * ch)));
    for (int i = 0; i < cols; ++i, ++k) {
      const int x0 = static_cast<int>(std::lround(left + i * cw));
      const int x1 = std::max(x0 + 1, static_cast<int>(std::lround(left + (i + 1) * cw)));
      if (x0 < plane.x0() || y0 < plane.y0() || x1 > plane.x1() || y1 > plane.y1()) return false;
      double m = 0.0;
      if (!plane.meanLuma(x0, y0, x1, y1, m)) return false;
      out[k] = m;
      sum += m;
    }
  }
  const double mean = sum / static_cast<double>(out.size());
  double norm2 = 0.0;
  for (double& v : out) {
    v -= mean;
    norm2 += v * v;
  }
  // A patch flatter than about half a grey level per cell carries no shape: all zero.
  const double inv = norm2 > 0.25 * static_cast<double>(out.size()) ? 1.0 / std::sqrt(norm2) : 0.0;
  for (double& v : out) v *= inv;
  return true;
}

double templateCorrelation(const std::vector<double>& a, const std::vector<double>& b) {
  double dot = 0.0;
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) dot += a[i] * b[i];
  return dot;
}

// ---- histograms --------------------------------------------------------------------------

void Histogram::resize(int bins) {
  values_.assign(static_cast<size_t>(std::max(bins, 0)), 0.0);
  touched_.clear();
  touched_.reserve(static_cast<size_t>(std::min(std::max(bins, 0), 4096)));
}

void Histogram::clear() {
  for (int b : touched_) values_[static_cast<size_t>(b)] = 0.0;
  touched_.clear();
}

double Histogram::normalise() {
  double sum = 0.0;
  for (int b : touched_) sum += values_[static_cast<size_t>(b)];
  if (sum > 0.0) {
    const double inv = 1.0 / sum;
    for (int b : touched_) values_[static_cast<size_t>(b)] *= inv;
  }
  return sum;
}

void Histogram::blend(const Histogram& other, double rate) {
  for (int b : touched_) values_[static_cast<size_t>(b)] *= (1.0 - rate);
  for (int b : other.touched_) add(b, rate * other.values_[static_cast<size_t>(b)]);
}

namespace {

/// Row range [ylo, yhi) and, per row, the column range of the pixels whose centres are inside
/// `e` and inside the plane; calls f(y, xlo, xhi, dy2_over_b2).
template <typename RowFn>
void forEachEllipseRow(const BinPlane& plane, const Ellipse& e, RowFn&& f) {
  const int ylo = std::max(plane.y0(), static_cast<int>(std::floor(e.cy - e.b - 0.5)));
  const int yhi = std::min(plane.y1(), static_cast<int>(std::ceil(e.cy + e.b + 0.5)) + 1);
  const double inv_b2 = 1.0 / (e.b * e.b);
  for (int y = ylo; y < yhi; ++y) {
    const double dy = (y + 0.5) - e.cy;
    const double ry = dy * dy * inv_b2;
    if (ry >= 1.0) continue;
    const double half = e.a * std::sqrt(1.0 - ry);
    // Columns whose centre x + 0.5 lies in (cx - half, cx + half), checked again per pixel.
    const int xlo = std::max(plane.x0(), static_cast<int>(std::floor(e.cx - half - 0.5)));
    const int xhi = std::min(plane.x1(), static_cast<int>(std::ceil(e.cx + half - 0.5)) + 1);
    if (xhi > xlo) f(y, xlo, xhi, ry);
  }
}

template <KernelProfile P>
inline double profileOf(double r) {
  if constexpr (P == KernelProfile::kEpanechnikov) return 1.0 - r;
  if constexpr (P == KernelProfile::kUniform) return 1.0;
  if constexpr (P == KernelProfile::kBiweight) return (1.0 - r) * (1.0 - r);
  return 0.0;
}
template <KernelProfile P>
inline double shadowOf(double r) {
  if constexpr (P == KernelProfile::kBiweight) return 2.0 * (1.0 - r);
  (void)r;
  return 1.0;
}

template <KernelProfile P>
double kernelHistogramT(const BinPlane& plane, const Ellipse& e, Histogram& out) {
  out.clear();
  double mass = 0.0;
  const double inv_a2 = 1.0 / (e.a * e.a);
  forEachEllipseRow(plane, e, [&](int y, int xlo, int xhi, double ry) {
    const uint16_t* row = plane.row(y);
    for (int x = xlo; x < xhi; ++x) {
      const double dx = (x + 0.5) - e.cx;
      const double r = dx * dx * inv_a2 + ry;
      if (r >= 1.0) continue;
      const double k = profileOf<P>(r);
      out.add(row[x], k);
      mass += k;
    }
  });
  out.normalise();
  return mass;
}

template <KernelProfile P>
StepSums stepSumsT(const BinPlane& plane, const Ellipse& e, double ta, double tb,
                   const std::vector<double>& weights) {
  StepSums s;
  const double inv_a2 = 1.0 / (e.a * e.a);
  const double inv_ta2 = 1.0 / (ta * ta);
  const double inv_tb2 = 1.0 / (tb * tb);
  forEachEllipseRow(plane, e, [&](int y, int xlo, int xhi, double ry) {
    const uint16_t* row = plane.row(y);
    const double py = y + 0.5;
    const double dy = py - e.cy;
    const double ry_t = dy * dy * inv_tb2;
    double G = 0, wgx = 0, wk = 0, wgr = 0, w_sum = 0, wr_t = 0;
    int n = 0;
    for (int x = xlo; x < xhi; ++x) {
      const double dx = (x + 0.5) - e.cx;
      const double r = dx * dx * inv_a2 + ry;
      if (r >= 1.0) continue;
      ++n;
      const double w = weights[row[x]];
      if (w == 0.0) continue;
      const double wg = w * shadowOf<P>(r);
      G += wg;
      wgx += wg * (x + 0.5);
      wk += w * profileOf<P>(r);
      wgr += wg * r;
      w_sum += w;
      wr_t += w * (dx * dx * inv_ta2 + ry_t);
    }
    s.G += G;
    s.wgx += wgx;
    s.wgy += G * py;
    s.wk += wk;
    s.wgr += wgr;
    s.w += w_sum;
    s.wr_target += wr_t;
    s.pixels += n;
  });
  return s;
}

}  // namespace

double kernelHistogram(const BinPlane& plane, const Ellipse& e, KernelProfile profile,
                       Histogram& out) {
  switch (profile) {
    case KernelProfile::kEpanechnikov:
      return kernelHistogramT<KernelProfile::kEpanechnikov>(plane, e, out);
    case KernelProfile::kUniform: return kernelHistogramT<KernelProfile::kUniform>(plane, e, out);
    case KernelProfile::kBiweight:
      return kernelHistogramT<KernelProfile::kBiweight>(plane, e, out);
  }
  return 0.0;
}

double ringHistogram(const BinPlane& plane, int ox0, int oy0, int ox1, int oy1, int ix0,
                     int iy0, int ix1, int iy1, Histogram& out) {
  out.clear();
  ox0 = std::max(ox0, plane.x0());
  oy0 = std::max(oy0, plane.y0());
  ox1 = std::min(ox1, plane.x1());
  oy1 = std::min(oy1, plane.y1());
  // Integer counts first, the bins in the order they are first met (the histogram's own
  // order, so its sums run as they would pixel by pixel), then one add per bin.
  thread_local std::vector<uint32_t> counts;
  thread_local std::vector<uint16_t> met;
  counts.assign(static_cast<size_t>(out.size()), 0u);
  met.clear();
  int count = 0;
  const auto take = [&](const uint16_t* row, int from, int to) {
    for (int x = from; x < to; ++x) {
      if (counts[row[x]]++ == 0u) met.push_back(row[x]);
    }
    count += std::max(0, to - from);
  };
  for (int y = oy0; y < oy1; ++y) {
    const uint16_t* row = plane.row(y);
    if (y >= iy0 && y < iy1) {  // skip the box itself
      take(row, ox0, std::min(ix0, ox1));
      take(row, std::max(ix1, ox0), ox1);
    } else {
      take(row, ox0, ox1);
    }
  }
  for (const uint16_t b : met) out.add(b, static_cast<double>(counts[b]));
  out.normalise();
  return count;
}

double bhattacharyya(const Histogram& p, const Histogram& q) {
  double rho = 0.0;
  for (int b : p.touched()) rho += std::sqrt(p[b] * q[b]);
  return std::min(rho, 1.0);
}

void binWeights(const Histogram& p, const Histogram& q, const Histogram* background,
                std::vector<double>& w, double background_share) {
  if (background == nullptr) {
    for (int u : p.touched()) {
      const double pu = p[u];
      w[static_cast<size_t>(u)] = pu > 0.0 ? std::sqrt(q[u] / pu) : 0.0;
    }
    return;
  }
  const double rho_q = bhattacharyya(p, q);
  const double rho_b = bhattacharyya(p, *background);
  const double inv_q = rho_q > 0.0 ? 1.0 / rho_q : 0.0;
  const double inv_b = rho_b > 0.0 ? 1.0 / rho_b : 0.0;
  for (int u : p.touched()) {
    const double pu = p[u];
    if (pu <= 0.0) {
      w[static_cast<size_t>(u)] = 0.0;
      continue;
    }
    const double wq = std::sqrt(q[u] / pu) * inv_q;
    const double wb = std::sqrt((*background)[u] / pu) * inv_b;
    w[static_cast<size_t>(u)] = background_share * std::max(0.0, wq - wb) +
                                (1.0 - background_share) * std::sqrt(q[u] / pu);
  }
}

StepSums stepSums(const BinPlane& plane, const Ellipse& kernel, double target_a, double target_b,
                  KernelProfile profile, const std::vector<double>& weights) {
  switch (profile) {
    case KernelProfile::kEpanechnikov:
      return stepSumsT<KernelProfile::kEpanechnikov>(plane, kernel, target_a, target_b, weights);
    case KernelProfile::kUniform:
      return stepSumsT<KernelProfile::kUniform>(plane, kernel, target_a, target_b, weights);
    case KernelProfile::kBiweight:
      return stepSumsT<KernelProfile::kBiweight>(plane, kernel, target_a, target_b, weights);
  }
  return {};
}

bool stepFromSums(const StepSums& s, ScaleUpdate update, double h0, double& cx, double& cy,
                  double& h1) {
  if (!(s.G > 0.0) || !(s.w > 0.0)) return false;
  cx = s.wgx / s.G;
  cy = s.wgy / s.G;
  if (update == ScaleUpdate::kPaper) {
    h1 = h0 * (1.0 - s.wk / s.G + s.wgr / s.G);
  } else {
    h1 = h0 * std::sqrt(std::max(0.0, 2.0 * s.wr_target / s.w));
  }
  return std::isfinite(cx) && std::isfinite(cy) && std::isfinite(h1) && h1 > 0.0;
}

}  // namespace endoservo::tracking::asms
