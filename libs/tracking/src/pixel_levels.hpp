#pragma once
// Grey levels of single pixels and clipped windows of an ImageView, shared by the marker and
// the wire-tip searches (marker.hpp, wire_tip.hpp). Luminance of colour frames uses the
// ITU-R BT.601 weights; a "level" is mirrored for a bright structure so that the structure is
// always the low end.
#include <algorithm>
#include <cmath>

#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking::levels {

// Radio-opaque markers and wires are darker than their surroundings, in fluoroscopy and in a
// camera's view of a phantom alike. A bright polarity was measured to lock onto specular
// highlights of natural scenes (vot2015_ball1), so only dark structures are searched; the
// level functions keep the polarity for an inverted display.
inline constexpr bool kPolarities[] = {true};

inline double luminance(const ImageView& f, int x, int y) {
  const uint8_t* p = f.data + static_cast<size_t>(y) * f.stride_bytes;
  switch (f.format) {
    case PixelFormat::kGrey8:
      return p[x];
    case PixelFormat::kRgb8:
      p += 3 * x;
      return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    case PixelFormat::kBgr8:
      p += 3 * x;
      return 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];
    case PixelFormat::kRgba8:
      p += 4 * x;
      return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    case PixelFormat::kBgra8:
      p += 4 * x;
      return 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];
  }
  return 0.0;
}

inline double level(const ImageView& f, bool dark, int x, int y) {
  const double v = luminance(f, x, y);
  return dark ? v : 255.0 - v;
}

/// [x0, x1) x [y0, y1), clipped to the image.
struct Window {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  int area() const { return empty() ? 0 : width() * height(); }
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

inline Window windowAt(const ImageView& f, double x, double y, double hx, double hy) {
  Window w{static_cast<int>(std::floor(x - hx)), static_cast<int>(std::floor(y - hy)),
           static_cast<int>(std::ceil(x + hx)), static_cast<int>(std::ceil(y + hy))};
  w.x0 = std::clamp(w.x0, 0, f.width);
  w.x1 = std::clamp(w.x1, 0, f.width);
  w.y0 = std::clamp(w.y0, 0, f.height);
  w.y1 = std::clamp(w.y1, 0, f.height);
  return w;
}

}  // namespace endoservo::tracking::levels
