#pragma once
// Frames between images and frame_t messages.
//   encode: a tracking::ImageView or cv::Mat (grey, RGB, BGR; alpha is dropped) -> frame_t,
//           raw (rows copied, stride = row size) or JPEG (OpenCV's encoder).
//   decode: frame_t -> DecodedFrame (an ImageView and a cv::Mat), after checking the header
//           against the data (problemWith); raw frames are viewed in place, JPEG ones decoded
//           and their decoded size checked against the header.
#include <cstdint>
#include <string>

#include <opencv2/core/mat.hpp>

#include "endoservo/lcm_types.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::messaging {

enum class FrameEncoding : uint8_t { kRaw, kJpeg };
/// "raw" or "jpeg"; throws InvalidMessage otherwise.
FrameEncoding frameEncodingFromString(const std::string& name);

struct FrameEncodeOptions {
  FrameEncoding encoding = FrameEncoding::kRaw;
  int jpeg_quality = 90;  ///< 1..100, used for kJpeg
};

/// Fills `out` from `image` (reusing out.data's capacity, so a camera loop does not
/// reallocate). out.pixel_spacing_mm becomes 0 (unknown): a source that knows its spacing sets
/// it afterwards. Throws InvalidMessage for an empty or oversized image or a bad quality.
void encodeFrame(const tracking::ImageView& image, int64_t utime, int64_t sequence,
                 const std::string& source, const FrameEncodeOptions& options,
                 endoservo_lcm::frame_t& out);
/// Same for a cv::Mat (CV_8UC1 grey, CV_8UC3 BGR, CV_8UC4 BGRA).
void encodeFrame(const cv::Mat& image, int64_t utime, int64_t sequence, const std::string& source,
                 const FrameEncodeOptions& options, endoservo_lcm::frame_t& out);

/// A frame's pixels. For raw frames the Mat and the view point into the message's data (the
/// message must outlive this, and nothing may write through the Mat); JPEG frames own theirs.
class DecodedFrame {
 public:
  const cv::Mat& mat() const { return mat_; }  ///< CV_8UC1 (grey) or CV_8UC3 (RGB or BGR order)
  tracking::ImageView view() const;
  tracking::PixelFormat format() const { return format_; }
  int width() const { return mat_.cols; }
  int height() const { return mat_.rows; }
  /// mm per px in the image plane, as the frame carried it; 0 = unknown.
  double pixelSpacingMm() const { return pixel_spacing_mm_; }

 private:
  friend DecodedFrame decodeFrame(const endoservo_lcm::frame_t& frame);
  cv::Mat mat_;
  tracking::PixelFormat format_ = tracking::PixelFormat::kGrey8;
  double pixel_spacing_mm_ = 0.0;
};

/// Throws InvalidMessage saying what is wrong (header vs data size, unknown format, JPEG that
/// does not decode or decodes to another size).
DecodedFrame decodeFrame(const endoservo_lcm::frame_t& frame);

}  // namespace endoservo::messaging
