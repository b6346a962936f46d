// Marker centring beside a clip: a clip touching the marker's front end (where the tip meets a
// clip as it is pushed past it) merges with its blob, and the centroid taken within the
// marker's reach is pulled less than half as far as the whole blob's (about 0.9 px against
// 4.7 px here). A clip beside the marker's middle lies within the reach and still pulls it
// (docs/tracker.md, known limits).
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "endoservo/tracking/image_view.hpp"
#include "marker.hpp"

namespace endoservo::tracking {
namespace {

// A wire ending in a marker bar (its centroid near (100, 100)), on a flat background; with
// `clip`, a clip 15 x 7 px as dark as the marker centred at (cx, cy), turned by `angle` deg.
cv::Mat markerFrame(bool clip, float cx = 100.0f, float cy = 108.0f, float angle = 0.0f) {
  cv::Mat f(200, 200, CV_8UC1, cv::Scalar(165));
  cv::line(f, {20, 100}, {93, 100}, cv::Scalar(115), 3, cv::LINE_AA);
  cv::line(f, {93, 100}, {107, 100}, cv::Scalar(45), 7, cv::LINE_AA);
  if (clip) {
    cv::ellipse(f, cv::RotatedRect({cx, cy}, {15.0f, 7.0f}, angle), cv::Scalar(40),
                cv::FILLED, cv::LINE_AA);
  }
  return f;
}

TEST(MarkerSplit, ClipMergedWithTheMarkerDoesNotPullTheCentroid) {
  const cv::Mat alone = markerFrame(false), beside = markerFrame(true, 112.0f, 108.0f, 45.0f);
  marker::MarkerModel model = marker::detect(viewOf(alone), Box::fromCorner(84, 84, 32, 32), 0.5);
  ASSERT_TRUE(model.present);
  ASSERT_TRUE(model.solid);
  const double mx = 100.0 - model.offset_x, my = 100.0 - model.offset_y;
  const double window_px = 19.2;  // the locator's window: 0.6 of the box side
  const marker::MarkerFix at_init = marker::centre(viewOf(alone), model, mx, my, window_px);
  ASSERT_TRUE(at_init.found);

  // Without the marker's blob size known, the whole merged blob's centroid: pulled to the clip.
  const marker::MarkerFix whole = marker::centre(viewOf(beside), model, mx, my, window_px);
  ASSERT_TRUE(whole.found);
  EXPECT_GT(whole.y - at_init.y, 2.0);

  model.centred_pixels = at_init.pixels;
  const marker::MarkerFix split = marker::centre(viewOf(beside), model, mx, my, window_px);
  ASSERT_TRUE(split.found);
  const double pull_whole = std::hypot(whole.x - at_init.x, whole.y - at_init.y);
  const double pull_split = std::hypot(split.x - at_init.x, split.y - at_init.y);
  EXPECT_LT(pull_split, 0.5 * pull_whole)
      << "at init (" << at_init.x << ", " << at_init.y << "), the whole blob (" << whole.x
      << ", " << whole.y << "), within reach (" << split.x << ", " << split.y << ")";
}

}  // namespace
}  // namespace endoservo::tracking
