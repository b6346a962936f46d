#pragma once
// Non-owning ImageView of OpenCV and ViSP images: nothing is copied, the view points into the
// image's own buffer, so the image must outlive the call that uses the view.
#include <visp3/core/vpImage.h>
#include <visp3/core/vpRGBa.h>

#include <opencv2/core/mat.hpp>

#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking {

/// CV_8UC1 -> kGrey8, CV_8UC3 -> kBgr8 (OpenCV's order), CV_8UC4 -> kBgra8. Any other type, an
/// empty Mat or a Mat with more than two dimensions throws InvalidInput naming the type.
/// Row padding (step) and sub-matrix views are honoured.
ImageView viewOf(const cv::Mat& m);
/// kGrey8.
ImageView viewOf(const vpImage<unsigned char>& i);
/// kRgba8 (vpRGBa is R, G, B, A bytes in that order).
ImageView viewOf(const vpImage<vpRGBa>& i);

/// Throws InvalidInput when `v` has no data, a non-positive size, or a stride shorter than a
/// row; `what` names the caller's input in the message.
void checkView(const ImageView& v, const char* what);

}  // namespace endoservo::tracking
