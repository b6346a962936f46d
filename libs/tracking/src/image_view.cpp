#include "endoservo/tracking/image_view.hpp"

#include <string>

namespace endoservo::tracking {

void checkView(const ImageView& v, const char* what) {
  const std::string name(what);
  if (v.data == nullptr) throw InvalidInput(name + ": image has no data (null pointer)");
  if (v.width <= 0 || v.height <= 0) {
    throw InvalidInput(name + ": image size " + std::to_string(v.width) + "x" +
                       std::to_string(v.height) + " is not positive");
  }
  const int bpp = bytesPerPixel(v.format);
  if (bpp == 0) throw InvalidInput(name + ": unknown pixel format");
  if (v.stride_bytes < static_cast<size_t>(v.width) * static_cast<size_t>(bpp)) {
    throw InvalidInput(name + ": stride " + std::to_string(v.stride_bytes) +
                       " bytes is shorter than a row of " + std::to_string(v.width) + " " +
                       toString(v.format) + " pixels");
  }
}

ImageView viewOf(const cv::Mat& m) {
  if (m.empty()) throw InvalidInput("cv::Mat: empty image");
  if (m.dims != 2) {
    throw InvalidInput("cv::Mat: " + std::to_string(m.dims) + " dimensions, expected 2");
  }
  ImageView v;
  switch (m.type()) {
    case CV_8UC1: v.format = PixelFormat::kGrey8; break;
    case CV_8UC3: v.format = PixelFormat::kBgr8; break;
    case CV_8UC4: v.format = PixelFormat::kBgra8; break;
    default:
      throw InvalidInput("cv::Mat: unsupported type " + cv::typeToString(m.type()) +
                         " (expected CV_8UC1 grey, CV_8UC3 BGR or CV_8UC4 BGRA)");
  }
  v.data = m.ptr<uint8_t>(0);
  v.width = m.cols;
  v.height = m.rows;
  v.stride_bytes = m.step[0];
  return v;
}

ImageView viewOf(const vpImage<unsigned char>& i) {
  ImageView v;
  v.data = i.bitmap;
  v.width = static_cast<int>(i.getWidth());
  v.height = static_cast<int>(i.getHeight());
  v.stride_bytes = i.getWidth();
  v.format = PixelFormat::kGrey8;
  return v;
}

ImageView viewOf(const vpImage<vpRGBa>& i) {
  ImageView v;
  v.data = reinterpret_cast<const uint8_t*>(i.bitmap);
  v.width = static_cast<int>(i.getWidth());
  v.height = static_cast<int>(i.getHeight());
  v.stride_bytes = static_cast<size_t>(i.getWidth()) * sizeof(vpRGBa);
  v.format = PixelFormat::kRgba8;
  return v;
}

}  // namespace endoservo::tracking
