#pragma once
// Public value types of the tip tracker. Pixel coordinates: x right, y down, origin at the
// top-left corner of the top-left pixel, so pixel (i, j) covers [i, i+1) x [j, j+1) and its
// centre is (i + 0.5, j + 0.5). Boxes in files (OTB ground truth) are converted at the edge.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::tracking {

/// Root of the tracking library's errors.
class TrackingError : public core::Error {
 public:
  using core::Error::Error;
};
/// A box or image that cannot be tracked (zero size, outside the image, NaN).
class InvalidInput : public TrackingError {
 public:
  using TrackingError::TrackingError;
};

/// Axis-aligned box by its centre and size, in pixels.
struct Box {
  double cx = 0.0;
  double cy = 0.0;
  double width = 0.0;
  double height = 0.0;
  double left() const { return cx - 0.5 * width; }
  double top() const { return cy - 0.5 * height; }
  static Box fromCorner(double x, double y, double w, double h) {
    return Box{x + 0.5 * w, y + 0.5 * h, w, h};
  }
};

/// A point in the image, px (same convention as Box).
struct PointPx {
  double x = 0.0;
  double y = 0.0;
};

enum class TrackStatus : uint8_t {
  kTracking = 0,       ///< similarity at or above the low-confidence threshold
  kLowConfidence = 1,  ///< similarity below it, or the scale check failed: do not servo on it
  kLost = 2,           ///< similarity below the loss threshold, or the target left the image
};
const char* toString(TrackStatus s);

/// What one update returns.
struct TrackResult {
  Box box;                  ///< always finite and inside the image
  double scale = 1.0;       ///< size relative to the initial box
  double similarity = 0.0;  ///< Bhattacharyya coefficient in [0, 1]
  TrackStatus status = TrackStatus::kLost;
  int iterations = 0;       ///< mean-shift iterations used this frame
  /// Why this status: how the fix was found, or which candidate was refused and why (a
  /// string literal, never null; no allocation per frame).
  const char* status_text = "";
};

/// Pixel layouts the tracker reads. kBgra8 is OpenCV's 4-channel order (CV_8UC4).
enum class PixelFormat : uint8_t { kGrey8, kRgb8, kBgr8, kRgba8, kBgra8 };
int bytesPerPixel(PixelFormat f);
const char* toString(PixelFormat f);
/// True for the formats with three colour channels (all but kGrey8).
inline bool isColour(PixelFormat f) { return f != PixelFormat::kGrey8; }

/// A non-owning view of a frame: the tracker reads only the pixels around the target through
/// it, so nothing copies whole frames. `stride_bytes` is the distance between row starts.
struct ImageView {
  const uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  size_t stride_bytes = 0;
  PixelFormat format = PixelFormat::kGrey8;
};

}  // namespace endoservo::tracking
