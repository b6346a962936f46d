#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking {

const char* toString(TrackStatus s) {
  switch (s) {
    case TrackStatus::kTracking: return "tracking";
    case TrackStatus::kLowConfidence: return "low_confidence";
    case TrackStatus::kLost: return "lost";
  }
  return "unknown";
}

int bytesPerPixel(PixelFormat f) {
  switch (f) {
    case PixelFormat::kGrey8: return 1;
    case PixelFormat::kRgb8:
    case PixelFormat::kBgr8: return 3;
    case PixelFormat::kRgba8:
    case PixelFormat::kBgra8: return 4;
  }
  return 0;
}

const char* toString(PixelFormat f) {
  switch (f) {
    case PixelFormat::kGrey8: return "grey8";
    case PixelFormat::kRgb8: return "rgb8";
    case PixelFormat::kBgr8: return "bgr8";
    case PixelFormat::kRgba8: return "rgba8";
    case PixelFormat::kBgra8: return "bgra8";
  }
  return "unknown";
}

}  // namespace endoservo::tracking
