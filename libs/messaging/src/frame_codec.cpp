#include "endoservo/messaging/frame_codec.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstring>
#include <vector>

#include "endoservo/messaging/error.hpp"
#include "endoservo/messaging/validate.hpp"

namespace endoservo::messaging {
namespace {

using endoservo_lcm::frame_t;
using tracking::ImageView;
using tracking::PixelFormat;

int viewBytesPerPixel(PixelFormat f) {
  switch (f) {
    case PixelFormat::kGrey8: return 1;
    case PixelFormat::kRgb8:
    case PixelFormat::kBgr8: return 3;
    default: return 4;  // RGBA / BGRA
  }
}

/// The message format for a view's format (alpha dropped), and whether the view is RGB-ordered.
int8_t messageFormat(PixelFormat f) {
  switch (f) {
    case PixelFormat::kGrey8: return frame_t::FORMAT_GREY8;
    case PixelFormat::kRgb8: return frame_t::FORMAT_RGB8;
    case PixelFormat::kBgr8: return frame_t::FORMAT_BGR8;
    case PixelFormat::kRgba8: return frame_t::FORMAT_RGB8;
    default: return frame_t::FORMAT_BGR8;  // BGRA
  }
}

void checkImage(const ImageView& v) {
  if (v.data == nullptr || v.width <= 0 || v.height <= 0)
    throw InvalidMessage("encodeFrame: empty image (" + std::to_string(v.width) + "x" +
                         std::to_string(v.height) + ")");
  if (v.width > kMaxFrameSidePx || v.height > kMaxFrameSidePx)
    throw InvalidMessage("encodeFrame: image " + std::to_string(v.width) + "x" +
                         std::to_string(v.height) + " exceeds the " +
                         std::to_string(kMaxFrameSidePx) + " px limit");
  if (v.stride_bytes < static_cast<size_t>(v.width) * viewBytesPerPixel(v.format))
    throw InvalidMessage("encodeFrame: stride " + std::to_string(v.stride_bytes) +
                         " shorter than a row");
}

}  // namespace

FrameEncoding frameEncodingFromString(const std::string& name) {
  if (name == "raw") return FrameEncoding::kRaw;
  if (name == "jpeg") return FrameEncoding::kJpeg;
  throw InvalidMessage("frame encoding '" + name + "': expected raw or jpeg");
}

void encodeFrame(const ImageView& image, int64_t utime, int64_t sequence,
                 const std::string& source, const FrameEncodeOptions& options, frame_t& out) {
  checkImage(image);
  const int in_bpp = viewBytesPerPixel(image.format);
  const int8_t format = messageFormat(image.format);
  const int out_bpp = frameBytesPerPixel(format);
  out.utime = utime;
  out.sequence = sequence;
  out.source = source;
  out.width = image.width;
  out.height = image.height;
  out.format = format;
  out.pixel_spacing_mm = 0.0;  // unknown: a source that knows it sets it after encoding
  // A Mat header on the caller's pixels (not written).
  const cv::Mat in(image.height, image.width, CV_8UC(in_bpp), const_cast<uint8_t*>(image.data),
                   image.stride_bytes);
  if (options.encoding == FrameEncoding::kRaw) {
    out.encoding = frame_t::ENCODING_RAW;
    out.stride = image.width * out_bpp;
    out.data.resize(static_cast<size_t>(out.stride) * static_cast<size_t>(image.height));
    cv::Mat dst(image.height, image.width, CV_8UC(out_bpp), out.data.data(),
                static_cast<size_t>(out.stride));
    if (in_bpp == out_bpp)
      in.copyTo(dst);
    else
      cv::cvtColor(in, dst, cv::COLOR_BGRA2BGR);  // drops alpha, keeps the channel order
  } else {
    if (options.jpeg_quality < 1 || options.jpeg_quality > 100)
      throw InvalidMessage("encodeFrame: JPEG quality " + std::to_string(options.jpeg_quality) +
                           " outside 1..100");
    out.encoding = frame_t::ENCODING_JPEG;
    out.stride = 0;
    // imencode expects BGR order for colour.
    cv::Mat bgr;
    if (in_bpp == 1)
      bgr = in;
    else if (image.format == PixelFormat::kRgb8)
      cv::cvtColor(in, bgr, cv::COLOR_RGB2BGR);
    else if (image.format == PixelFormat::kRgba8)
      cv::cvtColor(in, bgr, cv::COLOR_RGBA2BGR);
    else if (in_bpp == 4)
      cv::cvtColor(in, bgr, cv::COLOR_BGRA2BGR);
    else
      bgr = in;
    std::vector<uint8_t> jpeg;
    if (!cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality}))
      throw InvalidMessage("encodeFrame: the JPEG encoder failed");
    out.data.assign(jpeg.begin(), jpeg.end());
  }
  out.num_data_bytes = static_cast<int32_t>(out.data.size());
}

void encodeFrame(const cv::Mat& image, int64_t utime, int64_t sequence, const std::string& source,
                 const FrameEncodeOptions& options, frame_t& out) {
  if (image.empty() || image.dims != 2 || image.depth() != CV_8U)
    throw InvalidMessage("encodeFrame: need a non-empty 2D 8-bit cv::Mat");
  ImageView v;
  v.data = image.data;
  v.width = image.cols;
  v.height = image.rows;
  v.stride_bytes = image.step[0];
  switch (image.channels()) {
    case 1: v.format = PixelFormat::kGrey8; break;
    case 3: v.format = PixelFormat::kBgr8; break;
    case 4: v.format = PixelFormat::kBgra8; break;
    default:
      throw InvalidMessage("encodeFrame: cv::Mat with " + std::to_string(image.channels()) +
                           " channels");
  }
  encodeFrame(v, utime, sequence, source, options, out);
}

tracking::ImageView DecodedFrame::view() const {
  ImageView v;
  v.data = mat_.data;
  v.width = mat_.cols;
  v.height = mat_.rows;
  v.stride_bytes = mat_.step[0];
  v.format = format_;
  return v;
}

DecodedFrame decodeFrame(const frame_t& frame) {
  const std::string problem = problemWith(frame);
  if (!problem.empty()) throw InvalidMessage("decodeFrame: " + problem);
  DecodedFrame d;
  d.pixel_spacing_mm_ = frame.pixel_spacing_mm;
  const int bpp = frameBytesPerPixel(frame.format);
  d.format_ = frame.format == frame_t::FORMAT_GREY8  ? PixelFormat::kGrey8
              : frame.format == frame_t::FORMAT_RGB8 ? PixelFormat::kRgb8
                                                     : PixelFormat::kBgr8;
  if (frame.encoding == frame_t::ENCODING_RAW) {
    d.mat_ = cv::Mat(frame.height, frame.width, CV_8UC(bpp),
                     const_cast<uint8_t*>(frame.data.data()), static_cast<size_t>(frame.stride));
    return d;
  }
  const cv::Mat encoded(1, frame.num_data_bytes, CV_8UC1, const_cast<uint8_t*>(frame.data.data()));
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(encoded, bpp == 1 ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw InvalidMessage(std::string("decodeFrame: JPEG decoder: ") + e.what());
  }
  if (decoded.empty()) throw InvalidMessage("decodeFrame: JPEG data does not decode");
  if (decoded.cols != frame.width || decoded.rows != frame.height)
    throw InvalidMessage("decodeFrame: JPEG decodes to " + std::to_string(decoded.cols) + "x" +
                         std::to_string(decoded.rows) + ", header says " +
                         std::to_string(frame.width) + "x" + std::to_string(frame.height));
  if (frame.format == frame_t::FORMAT_RGB8) cv::cvtColor(decoded, decoded, cv::COLOR_BGR2RGB);
  d.mat_ = decoded;
  return d;
}

}  // namespace endoservo::messaging
